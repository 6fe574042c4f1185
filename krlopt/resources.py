"""The one place that finds grammars/, templates/ and robots/.

In a wheel they live in ``krlopt/_data/<name>``; in a source checkout (editable install or
running from the tree) they are the top-level folders beside the ``krlopt`` package.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


@cache
def data_dir(name: str) -> Path:
    """Folder ``name`` (``grammars``, ``templates`` or ``robots``)."""
    for candidate in (_PACKAGE / "_data" / name, _PACKAGE.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"krlopt data folder {name!r} not found (broken installation?)")


def grammar_path(filename: str) -> Path:
    return data_dir("grammars") / filename


def template_dir() -> Path:
    return data_dir("templates")


def robot_dir() -> Path:
    return data_dir("robots")
