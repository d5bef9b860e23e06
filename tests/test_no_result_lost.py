"""No result lost: --out is claimed atomically, Ctrl-C twice or at start-up, OS errors."""

import errno
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import srnn_drake.cli
import srnn_drake.run
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.cli import main
from srnn_drake.core.errors import ConfigError
from srnn_drake.run_folder import what_ran, write_run_folder
from srnn_drake.scenario import load_scenario

KINEMATIC = ["run", "--backend", "kinematic", "--quiet"]


def short_result(seconds=1.6, seed=0):
    scenario = load_scenario(scenario_name="e1")
    scenario.simulation_duration, scenario.random_seed = seconds, seed
    scenario.visualization.figures = False
    return run_kinematic(scenario)


def cli(*args):
    """srnn-drake in a fresh interpreter, from its own folder (never the checkout)."""
    return subprocess.Popen([sys.executable, "-m", "srnn_drake", *args], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            cwd=os.path.dirname(args[-1]))


def read_until(stream, text, timeout=120.0):
    """Read ``stream`` one character at a time until ``text`` has appeared."""
    seen, deadline = "", time.monotonic() + timeout
    while text not in seen and time.monotonic() < deadline:
        char = stream.read(1)
        if not char:
            break
        seen += char
    return seen


def test_a_second_writer_never_replaces_the_first(tmp_path):
    out = tmp_path / "run"
    write_run_folder(short_result(seed=1), out)
    with pytest.raises(ConfigError, match="holds an earlier run; pass --force.*kept in"):
        write_run_folder(short_result(seed=2), out)
    assert json.loads((out / "summary.json").read_text())["random_seed"] == 1
    assert json.loads((tmp_path / "run.1" / "summary.json").read_text())["random_seed"] == 2
    write_run_folder(short_result(seed=3), out, replace=True)
    assert json.loads((out / "summary.json").read_text())["random_seed"] == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.1"]
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("keep")
    with pytest.raises(ConfigError, match="is not a run folder"):
        write_run_folder(short_result(seed=4), tmp_path / "other", replace=True)
    assert [p.name for p in (tmp_path / "other").iterdir()] == ["notes.txt"]


def test_a_run_that_finds_out_taken_at_write_time_keeps_both(tmp_path, monkeypatch, capsys):
    # The other run of the race finishes first, after this one checked --out.
    out = tmp_path / "run"
    real = srnn_drake.run.run_backend

    def racing(scenario, backend, **kwargs):
        write_run_folder(short_result(seed=7), out)
        return real(scenario, backend, **kwargs)

    monkeypatch.setattr(srnn_drake.run, "run_backend", racing)
    assert main([*KINEMATIC, "--duration", "1.6", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds an earlier run" in err and "run.1" in err
    assert json.loads((out / "summary.json").read_text())["random_seed"] == 7
    assert json.loads((tmp_path / "run.1" / "summary.json").read_text())["random_seed"] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.1"]


def test_two_runs_started_together_on_one_out_cannot_both_succeed(tmp_path):
    out = tmp_path / "same"
    runs = [cli(*KINEMATIC, "--duration", "8", "--seed", str(seed), "--out", str(out))
            for seed in (1, 2)]
    codes = [run.wait(timeout=300) for run in runs]
    assert sorted(codes) == [0, 2], [run.stderr.read() for run in runs]
    winner = (1, 2)[codes.index(0)]
    assert json.loads((out / "summary.json").read_text())["random_seed"] == winner


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EACCES])
def test_an_os_error_while_writing_is_one_line_and_leaves_no_folder(tmp_path, monkeypatch,
                                                                    capsys, code):
    def full(*args, **kwargs):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(np, "savez_compressed", full)
    out = tmp_path / "run"
    assert main([*KINEMATIC, "--duration", "1.6", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.splitlines() == [f"srnn-drake: error: [Errno {code}] cannot write the run "
                                f"folder {out}: {os.strerror(code)}"]
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_during_start_up_exits_130_on_one_line(tmp_path):
    out = tmp_path / "run"
    process = cli("run", "--out", str(out))  # the drake backend: seconds of start-up
    time.sleep(0.5)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    # A fast machine may have drawn the progress bar's first frame already.
    lines = [line for line in re.split(r"[\r\n]", err) if line.strip()]
    others = [line for line in lines[:-1] if not re.match(r"drake:\s+0%\|", line)]
    assert lines[-1:] == ["srnn-drake: interrupted during start-up; nothing was written"], err
    assert others == [], err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_inside_an_extension_import_is_the_same_one_line(monkeypatch, capsys):
    """A C extension's initialization turns the KeyboardInterrupt into an ImportError."""
    def importing(argv):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as interrupt:
            raise ImportError("initialization failed") from interrupt

    monkeypatch.setattr(srnn_drake.cli, "_dispatch", importing)
    assert main(["run"]) == 130
    assert capsys.readouterr().err.splitlines() == [
        "srnn-drake: interrupted during start-up; nothing was written"]

    def missing(argv):
        raise ImportError("no module named x")

    monkeypatch.setattr(srnn_drake.cli, "_dispatch", missing)
    with pytest.raises(ImportError, match="no module named x"):
        main(["run"])


def test_ctrl_c_twice_says_what_it_does_and_still_writes_the_partial_run(tmp_path):
    out = tmp_path / "run"
    process = cli("run", "--backend", "kinematic", "--duration", "40000", "--out", str(out))
    read_until(process.stderr, "sim s")  # the loop runs
    time.sleep(1.0)
    process.send_signal(signal.SIGINT)
    first = time.monotonic()
    seen = read_until(process.stderr, "(Ctrl-C again is ignored)")
    said_after = time.monotonic() - first
    process.send_signal(signal.SIGINT)  # while the partial run is written
    out_text, err = process.communicate(timeout=120)
    err = seen + err
    assert process.returncode == 130, err
    assert f"stopping at the next segment; writing the partial run to {out}" in err
    assert said_after < 5.0
    assert "Traceback" not in err and "of 40000 simulated s" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["requested_duration_s"] == 40000
    assert (out / "figures" / "paths.png").is_file()
    assert f"segments: {summary['segments']}" in out_text  # the summary is printed
    rerun = load_scenario(filename=str(out / "scenario.yaml"))
    assert rerun.simulation_duration == pytest.approx(summary["sim_time_s"])
    assert (out / "scenario.yaml").read_text().startswith("# Interrupted: ran ")
    assert not list(tmp_path.glob(".run.*"))


def test_what_ran_keeps_the_duration_asked_for_beside_the_one_reached():
    result = short_result(4.0)
    assert what_ran(result)[0] is result.scenario  # complete: recorded as it is
    result.summary["complete"] = False
    scenario, summary = what_ran(result)
    assert summary["requested_duration_s"] == 4.0 and scenario.simulation_duration == 4.0
    result.records, result.summary["segments"] = result.records[:2], 2
    scenario, summary = what_ran(result)
    assert scenario.simulation_duration == pytest.approx(1.6)
    assert summary["requested_duration_s"] == 4.0 and result.scenario.simulation_duration == 4.0
