"""Ctrl-C or SIGTERM ends a run cleanly: partial run folder, marked incomplete, exit 130."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from srnn_drake.core.model_io import load_model


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_keeps_a_consistent_partial_folder(tmp_path, sig):
    out = tmp_path / "run"
    process = subprocess.Popen(
        [sys.executable, "-m", "srnn_drake", "run", "--backend", "kinematic",
         "--duration", "40000", "--out", str(out)],
        stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=tmp_path)
    # Wait until the progress bar is up (the loop has started), then a bit more.
    deadline = time.monotonic() + 60
    seen = ""
    while time.monotonic() < deadline and "sim s" not in seen:
        seen += process.stderr.read(1)
    time.sleep(1.0)
    process.send_signal(sig)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "interrupted after" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert 0 < summary["segments"] < 50000
    assert summary["sim_time_s"] == pytest.approx(summary["segments"] * 0.8)
    log = np.load(out / "log.npz")
    assert log["plan"].shape[0] == summary["segments"]
    assert load_model(out / "model.npz", 15).weights.shape == (225, 225)
    assert not list(tmp_path.glob(".run.partial-*"))
