"""krlopt.krl"""
