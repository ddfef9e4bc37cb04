"""``report``: a self-contained HTML page, rendered by headless Chromium (no network, no scripts)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import DATA
from helpers import run_cli
from test_check import copy_sample

from colmap_holdout import CAVEAT
from colmap_holdout.delivery.report.html import OUTPUT_NAME

BRIGHTON_IMAGES = DATA / "brighton_beach" / "images"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
INSTALL = "apt-get install -y chromium"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync")


def require_chromium() -> str:
    """The Chromium binary; without one the test skips, except under ``CI=true``, where it fails."""
    if CHROMIUM is None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"headless Chromium is missing under CI=true (scripts/run_tests.sh installs it: {INSTALL})")
        pytest.skip(f"headless Chromium not installed ({INSTALL})")
    return CHROMIUM


def chromium(*args: str) -> subprocess.CompletedProcess[str]:
    """Run headless Chromium with a fresh profile and logging on stderr."""
    assert CHROMIUM is not None
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
                               *args], capture_output=True, text=True, timeout=120, check=False)


def test_page_is_self_contained_and_escaped(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    root = copy_sample(tmp_path / 'odd <b>&"name')
    run = run_cli(capsys, "report", root, "--tolerance", "0.45")
    assert run.code == 0, run.stderr
    page = (root / OUTPUT_NAME).read_text()
    assert "<script" not in page.lower() and "http://" not in page.replace('xmlns="http://www.w3.org/2000/svg"', "")
    assert "https://" not in page and "<link" not in page and "@import" not in page
    assert 'odd &lt;b&gt;&amp;&quot;name' in page and 'odd <b>&"name' not in page
    assert '<div id="verdict" class="verdict" style="background:#cf222e">FAIL</div>' in page
    assert "0.493 m &gt; 0.45 m" in page and page.count("<svg") == 6  # hold-out, plan, arrows, depth profile and
    assert '<svg id="overlap-map"' in page and '<svg id="track-histogram"' in page  # the survey data's two
    assert page.count(" ".join(CAVEAT.split()[:6])) == 1  # the caveat once per page, not once per finding card
    assert page.count('class="arrow-head"') == 18  # one residual arrow per camera, its head scaled with it
    assert "focal drift +0.309 (red)" in page and ">prior</text>" in page
    assert page.count("<polygon") == 2 + 1 + 18 + 1  # two held-out images, a legend symbol, the heads, a GCP key
    again = run_cli(capsys, "report", root, "--output", root / OUTPUT_NAME)
    assert again.code == 2 and "--force" in again.stderr


def test_page_without_gnss(capsys: pytest.CaptureFixture[str], synthetic_workspace: Callable[..., Path]) -> None:
    root = synthetic_workspace(20, 400)
    run = run_cli(capsys, "report", root, "--quiet")
    assert run.code == 0 and run.stdout == ""  # the verdict is on the page, not in the exit code
    page = (root / OUTPUT_NAME).read_text()
    assert '<div id="verdict" class="verdict" style="background:#9a6700">UNVERIFIED</div>' in page
    assert "No GNSS alignment: external accuracy is unverified." in page
    assert page.count("<svg") == 1 and page.count("<rect") == 2  # one bar per held-out view
    assert not (root / "holdout_check.json").exists()


def test_a_missing_chromium_fails_under_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    """CI must not pass by skipping the browser test: there a missing Chromium is a failure."""
    monkeypatch.setattr(sys.modules[__name__], "CHROMIUM", None)
    monkeypatch.setenv("CI", "true")
    with pytest.raises(BaseException) as under_ci:  # catches a skip too, which must not happen here
        require_chromium()
    assert isinstance(under_ci.value, pytest.fail.Exception) and "missing under CI=true" in str(under_ci.value)
    monkeypatch.delenv("CI")
    with pytest.raises(BaseException) as elsewhere:
        require_chromium()
    assert isinstance(elsewhere.value, pytest.skip.Exception) and "not installed" in str(elsewhere.value)


def test_chromium_renders_the_verdict_without_console_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    require_chromium()
    monkeypatch.chdir(tmp_path)
    images = ["--image_path", str(BRIGHTON_IMAGES)] if BRIGHTON_IMAGES.is_dir() else []  # the gimbal record
    assert run_cli(capsys, "report", "--sample", "--tolerance", "12", *images).code == 0
    url = (tmp_path / OUTPUT_NAME).as_uri()
    dom = chromium("--dump-dom", url)
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert re.search(r'<div id="verdict"[^>]*>PASS</div>', dom.stdout)
    assert "complete, internally consistent, and the cameras and 3D points within tolerance" in dom.stdout
    assert "tolerance 12 m" in dom.stdout and CAVEAT.split(":")[0] in dom.stdout
    assert dom.stdout.count("<svg") == 6 and "DJI_0019.JPG" in dom.stdout
    overlap = re.search(r'<svg id="overlap-map".*?</svg>', dom.stdout, re.DOTALL)
    assert overlap is not None and overlap.group(0).count('fill="#1a9850"') > 10  # cells seen by 5 or more images
    assert overlap.group(0).count('r="3" fill="#1f2328"') == 18 + 1  # the camera centres and the legend's
    histogram = re.search(r'<svg id="track-histogram".*?</svg>', dom.stdout, re.DOTALL)
    assert histogram is not None and "track length 10+: 1 points" in histogram.group(0)
    if images:
        table = re.search(r'<table id="orientation-table">.*?</table>', dom.stdout, re.DOTALL)
        assert table is not None and table.group(0).count('<tr class="fail">') == 6
    console = [line for line in dom.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line
               or "Refused to" in line or "net::ERR" in line]
    assert console == []
    shot = tmp_path / "shot.png"
    screenshot = chromium("--hide-scrollbars", "--window-size=1200,1600", f"--screenshot={shot}", url)
    assert screenshot.returncode == 0 and shot.stat().st_size > 20_000
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
