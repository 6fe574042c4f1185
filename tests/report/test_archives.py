"""`diff` and `review` read a controller archive (.zip) like the folder it holds."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest
from click.testing import CliRunner

from krlopt.cli import cli

from ..conftest import SAMPLES


def zip_folder(folder: Path, archive: Path) -> Path:
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(folder).as_posix())
    return archive


@pytest.fixture(scope="module")
def kleben(tmp_path_factory):
    base = tmp_path_factory.mktemp("zips")
    orig = zip_folder(SAMPLES / "kleben_seitenwand", base / "kleben.zip")
    r = CliRunner().invoke(cli, ["optimize", str(orig), "-o", str(base / "kleben_out.zip"), "--no-progress",
                                 "--jobs", "1"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(cli, ["optimize", str(SAMPLES / "kleben_seitenwand"), "-o", str(base / "out"),
                                 "--no-progress", "--jobs", "1"])
    assert r.exit_code == 0, r.output
    return base


def test_diff_of_two_archives_is_the_diff_of_their_folders(kleben):
    runner = CliRunner()
    zipped = runner.invoke(cli, ["diff", str(kleben / "kleben.zip"), str(kleben / "kleben_out.zip")])
    folders = runner.invoke(cli, ["diff", str(SAMPLES / "kleben_seitenwand"), str(kleben / "out")])
    assert zipped.exit_code == 0 and folders.exit_code == 0
    assert "Binary files" not in zipped.stdout
    assert zipped.stdout == folders.stdout and "+++ b/KlebenSeitenwand.src" in zipped.stdout
    assert "2 file(s) differ" in zipped.stderr


def test_diff_of_an_archive_and_a_folder(kleben):
    r = CliRunner().invoke(cli, ["diff", str(SAMPLES / "kleben_seitenwand"), str(kleben / "kleben_out.zip")])
    assert r.exit_code == 0 and "+++ b/KlebenSeitenwand.dat" in r.stdout


def test_a_broken_archive_is_an_error(tmp_path):
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"PK\x03\x04 not really")
    r = CliRunner().invoke(cli, ["diff", str(bad), str(SAMPLES / "kleben_seitenwand")])
    assert r.exit_code == 2 and "bad.zip" in r.stderr and "Traceback" not in r.output


def test_review_of_two_archives(kleben, tmp_path):
    page = tmp_path / "review.html"
    r = CliRunner().invoke(cli, ["review", str(kleben / "kleben.zip"), str(kleben / "kleben_out.zip"),
                                 "-o", str(page), "--tradeoff", ""])
    assert r.exit_code == 0, r.output
    html = page.read_text(encoding="utf-8")
    assert "ViaJustOptUp" in html and "kleben_out.zip" in html and "krlopt-archives-" not in html
    unrecognised = html[html.index('id="unrecognised"'):html.index('id="failed"')]
    assert "None." in unrecognised
