"""krlopt.measure"""
