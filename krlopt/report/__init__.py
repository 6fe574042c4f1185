"""krlopt.report"""
