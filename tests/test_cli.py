import contextlib
import io
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from srnn_drake.cli import main
from srnn_drake.core.errors import ConfigError
from srnn_drake.scenario import default_scenario_file, scenario_descriptions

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
    # Running again onto it is refused (a run folder is a result) unless --force.
    again = ["run", "--backend", "kinematic", "--duration", "8", "--quiet", "--no-learning",
             "--out", str(out)]
    assert main(again) == 2
    assert "pass --force to replace it" in capsys.readouterr().err
    assert json.loads((out / "summary.json").read_text())["segments"] == 20
    assert main(again + ["--force"]) == 0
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
    assert main(["bench", "core", "--json", "--repetitions", "2", "--lookahead-grids", "15"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert [g["grid_size"] for g in result["grids"]] == [15, 30, 60]
    for grid in result["grids"]:
        assert grid["plan_ms"] > 0 and grid["learn_ms"] > 0 and grid["learn_active_steps"] > 0
    small = result["grids"][0]
    assert small["plan_lookahead_cold_ms"] > 0 and small["lookahead_horizon"] == 80
    assert "plan_lookahead_ms" not in result["grids"][1]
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


def run_cli(args: list[str]) -> tuple[int, str, str]:
    """main(args) in this process: (exit code, stdout, stderr); usage errors included."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(args)
        except SystemExit as exc:  # argparse's usage errors and --help
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def assert_one_line_error(code: int, err: str, message: str = "") -> None:
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("srnn-drake: error: "), err
    assert message in err and "Traceback" not in err


def test_an_earlier_run_folder_is_never_replaced_without_force(tmp_path):
    """The issue's case: a Drake run folder with replay.html and diagram.dot."""
    earlier = tmp_path / "drake-run"
    earlier.mkdir()
    for name in ("summary.json", "replay.html", "diagram.dot"):
        (earlier / name).write_text("{}")
    code, _, err = run_cli(["run", "--backend", "kinematic", "--duration", "1",
                            "--quiet", "--out", str(earlier)])
    assert_one_line_error(code, err, f"--out {earlier} holds an earlier run; pass --force")
    assert sorted(p.name for p in earlier.iterdir()) == [
        "diagram.dot", "replay.html", "summary.json"]
    # An empty folder holds nothing to lose.
    empty = tmp_path / "empty"
    empty.mkdir()
    assert run_cli(["run", "--backend", "kinematic", "--duration", "1", "--quiet",
                    "--out", str(empty)])[0] == 0


def test_scenario_yaml_of_a_run_folder_reloads_alone_and_reruns_bit_identically(
        tmp_path, assert_same_run):
    first, second = tmp_path / "first", tmp_path / "second"
    assert run_cli(["run", "--backend", "kinematic", "--scenario", "e2", "--seed", "3",
                    "--duration", "24", "--quiet", "--out", str(first), "--scenario-text",
                    "{learner: {replays: 5}, station: {initial_position: [0.0, -0.6]}}"])[0] == 0
    code, _, err = run_cli(["run", "--backend", "kinematic", "--quiet", "--scenario-file",
                            str(first / "scenario.yaml"), "--out", str(second)])
    assert code == 0, err
    assert_same_run(first, second)
    summary = json.loads((second / "summary.json").read_text())
    assert summary["random_seed"] == 3 and summary["segments"] == 30
    # A name given for a one-scenario file says to leave it out.
    code, _, err = run_cli(["run", "--backend", "kinematic", "--scenario", "e1",
                            "--scenario-file", str(first / "scenario.yaml"),
                            "--out", str(tmp_path / "third")])
    assert_one_line_error(code, err, "holds one scenario, not named ones; leave --scenario out")


@pytest.mark.parametrize("args, message", [
    (["--seed", "-1"], "random_seed must be an integer in [0, 9223372036854775807], got -1"),
    (["--scenario-text", "{random_seed: -3}"], "random_seed must be an integer in [0, "),
    (["--seed", "1.5"], "argument --seed: invalid int value: '1.5'"),
    (["--duration", "nan"], "simulation_duration must be > 0 s and at most 100000 s, got nan"),
    (["--duration", "-4"], "simulation_duration must be > 0 s and at most 100000 s, got -4"),
    (["--duration", "0.2"], "simulation_duration must be at least one segment"),
    (["--model", "README.md"], "README.md is not an srnn_drake model file"),
    (["--model", "."], "model file . is not a file"),
    (["--scenario-file", "."], "scenario file . is not a file"),
    (["--out", "README.md"], "--out README.md exists and is not a folder"),
    (["--out", "README.md/run"], "--out README.md/run cannot be created: "),
    (["--out", ""], "--out must name a folder to create, got '.'"),
    (["--scenario-text", "{station: {safety: {post_stop: retract}}}", "--backend", "drake"],
     "station.safety.post_stop = 'retract' needs the kinematic backend"),
    (["--scenario-text", "{visualization: {meshcat: true}}"],
     "visualization.meshcat = true needs the drake backend"),
    (["--scenario-text", "{tool_radius: 0.05}"], "tool_radius was replaced by station.tool_radius"),
    (["--no-such-flag"], "unrecognized arguments: --no-such-flag"),
])
def test_every_bad_value_is_one_line_before_anything_starts(tmp_path, monkeypatch, args,
                                                            message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "README.md").write_text("# not a model\n")
    code, out, err = run_cli(["run", "--backend", "kinematic", "--duration", "1", *args])
    assert_one_line_error(code, err, message)
    assert out == "" and sorted(p.name for p in tmp_path.iterdir()) == ["README.md"]


def test_debug_is_accepted_anywhere(tmp_path):
    bad = ["--backend", "kinematic", "--seed", "-1", "--out", str(tmp_path / "x")]
    assert_one_line_error(*run_cli(["run", *bad])[::2])
    for args in (["--debug", "run", *bad], ["run", "--debug", *bad], ["run", *bad, "--debug"]):
        with pytest.raises(ConfigError, match="random_seed"):
            main(args)


def test_run_help_lists_the_packaged_scenarios_and_what_out_does():
    code, out, _ = run_cli(["run", "--help"])
    assert code == 0
    descriptions = scenario_descriptions(default_scenario_file())
    assert len(descriptions) >= 9 and all(descriptions.values())
    lines = out.splitlines()
    for name, text in descriptions.items():
        assert any(line.split() == [name, *text.split()] for line in lines), name
    flat = " ".join(out.split())
    assert "an existing run folder there is an error unless --force" in flat
    assert "DRAKE_ALLOW_NETWORK unset or including 'meshcat'" in flat


def test_timing_fields_say_what_they_are_and_printed_numbers_are_rounded(tmp_path):
    out = tmp_path / "run"
    code, printed, _ = run_cli(["run", "--backend", "kinematic", "--duration", "40",
                                "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    log = np.load(out / "log.npz")
    learning = np.any(log["alpha"] > 0, axis=1)
    assert 1 <= learning.sum() < len(learning)
    assert summary["learn_ms_median"] == float(np.median(log["learn_ms"]))
    assert summary["learn_ms_median_learning_segments"] == float(
        np.median(log["learn_ms"][learning]))
    values = dict(line.split(": ", 1) for line in printed.splitlines() if ": " in line)
    assert {"throughput_per_min", "learn_ms_median_learning_segments"} <= {
        k.strip() for k in values}
    for value in values.values():
        for number in re.findall(r"\d+\.\d+", value):
            assert len(number.split(".")[1]) <= 3, value


def _yaml(value) -> str:
    """A value as YAML flow text (JSON is YAML, except for NaN and infinities)."""
    if isinstance(value, float) and not np.isfinite(value):
        return ".nan" if np.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_yaml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(map(_yaml, value)) + "]"
    return json.dumps(value)


_numbers = st.one_of(st.integers(-3, 3), st.floats(-2.0, 2.0), st.sampled_from(
    [float("nan"), float("inf"), 0.0, 1e9]))
_point = st.lists(st.floats(-1.3, 1.3), min_size=1, max_size=3)
_fields = st.fixed_dictionaries({}, optional={
    "random_seed": st.one_of(st.integers(-5, 2 ** 64), st.just("seven")),
    "simulation_duration": _numbers,
    "via_points": st.lists(_point, max_size=3),
    "via_tolerance": _numbers,
    "via_timeout": st.one_of(st.none(), _numbers),
    "obstacles": st.lists(st.fixed_dictionaries({"center": _point, "radius": _numbers}),
                          max_size=2),
    "method": st.sampled_from(["srnn", "astar", "rrt"]),
    "network": st.fixed_dictionaries({"grid_size": st.integers(1, 8)}),
    "planner": st.fixed_dictionaries({}, optional={"steps": st.integers(0, 20),
                                                   "samples": st.integers(-1, 5)}),
    "learner": st.fixed_dictionaries({}, optional={"replays": _numbers,
                                                   "preset": st.sampled_from(["paper", "x"]),
                                                   "enabled": st.booleans()}),
    "station": st.fixed_dictionaries({}, optional={
        "tool_radius": _numbers, "initial_position": st.one_of(st.none(), _point),
        "safety": st.fixed_dictionaries({}, optional={
            "post_stop": st.sampled_from(["hold", "retract", "jump"]),
            "retract_distance": _numbers, "enabled": st.booleans()})}),
    "kinematic": st.fixed_dictionaries({}, optional={"lag": _numbers, "noise": _numbers}),
    "visualization": st.fixed_dictionaries({"meshcat": st.booleans()}),
    "start_position": _point,
    "no_such_key": _numbers,
})
_texts = st.one_of(st.just("{}"), _fields.map(_yaml), st.text(max_size=20))
_flags = st.lists(st.one_of(
    st.tuples(st.just("--seed"), st.one_of(st.integers(-3, 5).map(str), st.text(max_size=4))),
    st.tuples(st.just("--duration"), st.sampled_from(["1", "1.6", "0", "-1", "nan", "x"])),
    st.tuples(st.just("--model"), st.sampled_from(["README.md", "missing.npz", "."])),
    st.tuples(st.just("--scenario"), st.sampled_from(["e1", "smoke", "nope", ""])),
    st.tuples(st.just("--no-learning")), st.tuples(st.just("--debug-typo"))), max_size=3)


@settings(max_examples=int(os.environ.get("CLI_EXAMPLES", 25)), deadline=None)
@given(text=_texts, flags=_flags)
def test_random_scenarios_and_flags_run_or_fail_on_one_line(text, flags):
    """Exit 0 with a run folder, or exit 2 with one error line and no folder; nothing else."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "README.md").write_text("# not a model\n")
        out = tmp / "run"
        args = ["run", "--backend", "kinematic", "--quiet", "--duration", "1.6",
                "--out", str(out), "--scenario-text", text]
        # Keep each run to two segments, and the durations given here apply last.
        args += [word for flag in flags for word in flag]
        with contextlib.chdir(tmp):
            code, _, err = run_cli(args)
        event(f"exit {code}")
        if code == 0:
            assert (out / "summary.json").exists()
        else:
            assert_one_line_error(code, err)
            assert sorted(p.name for p in tmp.iterdir()) == ["README.md"]


def test_bench_core_refuses_lookahead_grids_it_does_not_bench(capsys):
    assert main(["bench", "core", "--lookahead-grids", "17"]) == 2
    assert "--lookahead-grids" in capsys.readouterr().err
