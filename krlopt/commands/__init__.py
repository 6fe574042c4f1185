"""One module per CLI command; each exposes a click command (see krlopt/cli.py)."""
