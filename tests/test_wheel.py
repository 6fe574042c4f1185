"""A plain (non-editable) install finds grammars, templates and robot data inside the wheel."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.conftest import ROOT

pytest.importorskip("hatchling", reason="hatchling (a [test] extra) builds the wheel")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(out), str(ROOT)], check=True, capture_output=True)
    (found,) = out.glob("krlopt-*.whl")
    return found


def test_wheel_holds_the_data_folders(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in ("krlopt/_data/grammars/krl_src.lark", "krlopt/_data/grammars/krl_common.lark",
                 "krlopt/_data/templates/via_ptp_fold.src.j2", "krlopt/_data/templates/review.html.j2",
                 "krlopt/_data/robots/kr210-r2700-2.toml", "fleet/__init__.py", "krlopt/cli.py"):
        assert name in names, name


def test_installed_copy_works_from_another_folder(wheel, tmp_path):
    """Unpacked like pip installs it and run from elsewhere: it finds its data in the wheel."""
    target = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(target)
    code = ("import krlopt.resources as r, krlopt.krl.values as v; "
            "print(r.data_dir('grammars')); print(v.parse_aggregate('{A1 1,A2 2}').number('A2'))")
    env = {**os.environ, "PYTHONPATH": str(target)}
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         check=True)
    grammars, value = run.stdout.split()
    assert Path(grammars) == target / "krlopt" / "_data" / "grammars"
    assert float(value) == 2.0
