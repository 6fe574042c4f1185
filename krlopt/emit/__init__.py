"""krlopt.emit"""
