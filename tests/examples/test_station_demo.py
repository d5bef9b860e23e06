"""The station example writes a replay HTML that opens offline."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

DEMO = Path(__file__).resolve().parents[2] / "examples" / "station_demo.py"


@pytest.mark.skipif(not DEMO.exists(), reason="examples/ is not installed with the package")
def test_demo_writes_offline_replay(tmp_path):
    # Meshcat is a localhost server: allow it, still no package downloads.
    env = dict(os.environ, DRAKE_ALLOW_NETWORK="meshcat")
    run = subprocess.run([sys.executable, str(DEMO), "--out", str(tmp_path),
                          "--duration", "1.5"], env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    html = (tmp_path / "replay.html").read_text()
    assert len(html) > 1_000_000  # the viewer is inlined
    assert "<scriptsrc=" not in html.replace(" ", "").lower()  # no external JS
    assert (tmp_path / "station.dot").read_text().startswith("digraph")
    assert (tmp_path / "log.npz").exists()
