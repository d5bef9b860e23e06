import json
import subprocess
import sys

import numpy as np
import pytest

from srnn_drake.cli import main

FILES = {"summary.json", "scenario.yaml", "model.npz", "log.npz", "figures/paths.png",
         "figures/dissonance.png", "figures/weight_change.png"}
KEYS = {"collisions", "learning_segments", "first_collision_time_s", "adaptation_time_s",
        "planned_hits_after_adaptation", "via_points_reached", "throughput_per_min",
        "detours", "segments", "sim_time_s", "wall_time_s"}


def test_run_kinematic_writes_a_run_folder(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "--backend", "kinematic", "--seed", "2", "--duration", "16",
                 "--quiet", "--out", str(out)])
    assert code == 0
    assert FILES <= {str(p.relative_to(out)) for p in out.rglob("*")}
    summary = json.loads((out / "summary.json").read_text())
    assert KEYS <= summary.keys()
    assert summary["segments"] == 20 and summary["random_seed"] == 2
    log = np.load(out / "log.npz")
    assert log["plan"].shape == (20, 17, 2) and log["alpha"].shape == (20, 16)
    assert str(out / "summary.json") in capsys.readouterr().out
    # Running again replaces the previous run folder.
    assert main(["run", "--backend", "kinematic", "--duration", "8", "--quiet",
                 "--no-learning", "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["segments"] == 10


def test_bad_input_exits_2_on_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "bad"
    result = subprocess.run(
        [sys.executable, "-m", "srnn_drake", "run", "--scenario-text",
         "{learner: {replays: 0}}", "--out", str(out)],
        capture_output=True, text=True, cwd=tmp_path)  # cwd: import the installed package
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "srnn-drake: error: learner.replays must be an integer >= 1, got 0"]
    assert not out.exists()
    assert main(["run", "--model", str(tmp_path / "missing.npz"), "--duration", "1",
                 "--out", str(out)]) == 2
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_refuses_to_replace_a_folder_that_is_not_a_run(tmp_path):
    (tmp_path / "keep.txt").write_text("precious")
    assert main(["run", "--backend", "kinematic", "--duration", "1", "--quiet",
                 "--out", str(tmp_path)]) == 2
    assert (tmp_path / "keep.txt").read_text() == "precious"


def test_bench_core_json(capsys):
    assert main(["bench", "core", "--json", "--repetitions", "2"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert [g["grid_size"] for g in result["grids"]] == [15, 30, 60]
    for grid in result["grids"]:
        assert grid["plan_ms"] > 0 and grid["learn_ms"] > 0 and grid["learn_active_steps"] > 0
    assert result["grids"][0]["weights_mb"] < result["grids"][2]["weights_mb"]


def test_smoke_scenario_on_drake_writes_every_file(tmp_path):
    out = tmp_path / "smoke"
    assert main(["run", "--scenario", "smoke", "--duration", "4", "--quiet",
                 "--out", str(out)]) == 0
    assert FILES | {"diagram.dot"} <= {str(p.relative_to(out)) for p in out.rglob("*")}
    summary = json.loads((out / "summary.json").read_text())
    assert KEYS | {"realtime_factor", "max_penetration_mm", "per_obstacle"} <= summary.keys()
    assert summary["backend"] == "drake" and summary["segments"] == 5
    log = np.load(out / "log.npz")
    assert log["tool_position"].shape[1] == 2 and log["time"].size > 300
    assert log["plan"].shape == (5, 17, 2)


def test_html_needs_the_drake_backend(tmp_path):
    assert main(["run", "--backend", "kinematic", "--html", "--duration", "1",
                 "--out", str(tmp_path / "x")]) == 2


@pytest.mark.parametrize("args, message", [
    (["--scenario-text", "{via_points: [[0.6, 0.1]]}"],
     "via_points[0] = [0.6, 0.1] lies inside obstacles[0]: it must be at least "
     "radius + tool_radius = 0.2333 from its center [0.6, 0.0]"),
    (["--scenario-file", "broken.yaml"],
     "cannot read scenario file broken.yaml: expected ',' or ']', but got '<stream end>' "
     "at line 2, column 1"),
    (["--scenario-text", "{obstacles: [{center: [0, 1.5], radius: 0.2}]}"],
     "obstacles[0].center = [0.0, 1.5] must be [x, y] within [-1, 1]"),
    (["--scenario-text", "{via_timeout: -2}"],
     "via_timeout must be >= 0 s (0 or null: never skip), got -2.0"),
])
def test_bad_scenarios_exit_2_with_one_line_and_no_run_folder(tmp_path, args, message):
    (tmp_path / "broken.yaml").write_text("e1: [unclosed\n")
    result = subprocess.run([sys.executable, "-m", "srnn_drake", "run", *args],
                            capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [f"srnn-drake: error: {message}"]
    assert result.stdout == ""
    assert [p.name for p in tmp_path.iterdir()] == ["broken.yaml"]  # no runs/ folder


def test_errors_are_printed_on_one_line(tmp_path, capsys):
    scenario = tmp_path / "multi.yaml"
    scenario.write_text("e1: {via_points: [[0.0, 0.0]]}\n")
    model = tmp_path / "bad\nname.npz"  # a file name with a line break
    code = main(["run", "--backend", "kinematic", "--scenario-file", str(scenario),
                 "--model", str(model), "--quiet", "--out", str(tmp_path / "out")])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("srnn-drake: error: model file")
    assert not (tmp_path / "out").exists()


def test_experiments_write_tables_and_figures(tmp_path):
    out = tmp_path / "exp"
    args = ["--backend", "kinematic", "--seeds", "0", "--duration", "16", "--workers", "1",
            "--out", str(out)]
    assert main(["experiment", "e1", *args]) == 0
    assert main(["experiment", "e2", *args]) == 0
    for name in ("e1.md", "e1.json", "e1_fig3.png", "e2.md", "e2.json", "e2_fig4.png",
                 "e1-seed0-learning/model.npz", "e1-seed0-no_learning/summary.json",
                 "e2-seed0-learning/summary.json"):
        assert (out / name).exists(), name
    medians = json.loads((out / "e1.json").read_text())["medians"]
    assert set(medians) == {"learning", "no_learning"}
    e2 = json.loads((out / "e2-seed0-learning" / "summary.json").read_text())
    assert len(e2["per_obstacle"]) == 2
    scenario_text = (out / "e2-seed0-learning" / "scenario.yaml").read_text()
    assert "e1-seed0-learning/model.npz" in scenario_text
