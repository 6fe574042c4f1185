"""Shared test fixtures: where ../shared is, the corpus, the samples."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("KRLOPT_SHARED", ROOT.parent / "shared"))
CORPUS = SHARED / "corpus" / "krl"
REFERENCE_ROBOTS = SHARED / "reference" / "robots"
SAMPLES = ROOT / "samples"


def _need(path: Path, what: str) -> Path:
    if not path.exists():
        pytest.skip(f"{what} not found at {path} (needs ../shared beside the checkout, "
                    "or KRLOPT_SHARED pointing at it)")
    return path


@pytest.fixture(scope="session")
def corpus_dir() -> Path:
    return _need(CORPUS, "the KRL corpus")


@pytest.fixture(scope="session")
def reference_robots_dir() -> Path:
    return _need(REFERENCE_ROBOTS, "the reference robot descriptions")


def corpus_files(*suffixes: str) -> list[Path]:
    """Corpus files with the given suffixes (case-insensitive), for parametrising; [] if absent."""
    if not CORPUS.is_dir():
        return []
    wanted = {s.lower() for s in suffixes}
    return sorted(p for p in CORPUS.rglob("*") if p.is_file() and p.suffix.lower() in wanted)


def tree_hash(root: Path) -> str:
    """Hash of every file's relative path and bytes below ``root`` (input-unchanged checks)."""
    digest = hashlib.sha256()
    for path in sorted(p for p in Path(root).rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()
