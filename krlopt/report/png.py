"""Figures to PNG files, written whole or not at all."""

from __future__ import annotations

import io
from pathlib import Path

from ..emit.write import write_atomic


def save_png(fig, path: Path | str, dpi: int = 100) -> Path:
    """Render a matplotlib figure as PNG (whatever the file name's ending) and write it atomically;
    an unwritable path is an :class:`~krlopt.errors.OutputError`."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    write_atomic(Path(path), buffer.getvalue())
    return Path(path)
