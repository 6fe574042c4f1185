"""krlopt.motion"""
