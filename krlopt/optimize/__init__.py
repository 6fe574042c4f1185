"""krlopt.optimize"""
