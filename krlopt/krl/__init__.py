"""KRL front end: read .src/.dat/.sub files into the records of :mod:`krlopt.krl.model`."""

from .config import load_config
from .discover import Discovery, ProgramFiles, discover, discover_all
from .parse import find_dat, parse_dat, parse_program, parse_src
from .source import decode_source, read_source
from .values import parse_aggregate, parse_value

__all__ = [
    "Discovery", "ProgramFiles", "decode_source", "discover", "discover_all", "find_dat", "load_config",
    "parse_aggregate", "parse_dat", "parse_program", "parse_src", "parse_value", "read_source",
]
