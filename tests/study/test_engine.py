"""The multi-run engine: executions agree, failures are recorded, complete runs are skipped."""

import json

import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.study import engine
from srnn_drake.study.engine import RunSpec, require_ok, run_specs

SMOKE = dict(scenario="smoke", duration=4.0)


def _row(spec, result):
    """A measure: identity and a few non-timing metrics."""
    s = result.summary
    return {"label": spec.label, "seed": spec.seed, "collisions": s["collisions"],
            "via": s["via_points_reached"], "segments": s["segments"]}


def test_serial_and_process_executions_give_the_same_rows_in_spec_order():
    specs = [RunSpec(seed=seed, label=f"s{seed}", **SMOKE) for seed in (3, 0, 1)]
    seen = []
    serial = require_ok(run_specs(specs, _row, execution="serial",
                                  progress=lambda done, total: seen.append((done, total))))
    assert [r["seed"] for r in serial] == [3, 0, 1]
    assert all(r["segments"] == 5 for r in serial)  # 4 s of 0.8 s segments
    assert seen == [(0, 3), (1, 3), (2, 3), (3, 3)]
    parallel = require_ok(run_specs(specs, _row, execution="process", workers=2))
    assert parallel == serial


def test_overrides_seed_and_model_reach_the_scenario(tmp_path):
    (tmp_path / "run").mkdir()
    for name in ("run/model.npz", "occupancy.npz"):
        (tmp_path / name).write_bytes(b"x")  # validation checks that the files exist
    spec = RunSpec(scenario="e1", overrides=("{learner: {eta: 3.0}}", "{learner: {eta: 4.0}}"),
                   seed=7, duration=2.4, model=str(tmp_path / "run" / "model.npz"))
    scenario = spec.scenario_object()
    assert scenario.learner.eta == 4.0  # applied in order
    assert scenario.random_seed == 7 and scenario.simulation_duration == 2.4
    assert scenario.initial_model.endswith("run/model.npz")
    grid = RunSpec(scenario="e1", model=str(tmp_path / "occupancy.npz")).scenario_object()
    assert grid.astar.initial_occupancy.endswith("occupancy.npz") and not grid.initial_model


def test_a_failed_run_is_recorded_and_the_others_go_on(tmp_path):
    good = RunSpec(seed=0, label="good", out=str(tmp_path / "good"), **SMOKE)
    bad = RunSpec(overrides=("{learner: {eta: -1.0}}",), label="bad",
                  out=str(tmp_path / "bad"), **SMOKE)
    outcomes = run_specs([bad, good], execution="serial")
    assert [o.status for o in outcomes] == ["failed", "ok"]
    assert "ConfigError" in outcomes[0].error and "eta" in outcomes[0].error
    error = json.loads(bad.error_file.read_text())
    assert error["label"] == "bad" and "eta" in error["traceback"]
    assert not (tmp_path / "bad").exists()
    assert json.loads((tmp_path / "good" / "summary.json").read_text())["complete"]
    with pytest.raises(RuntimeError, match="1 of 2 runs failed: bad seed 0: ConfigError"):
        require_ok(outcomes)


def test_resume_skips_complete_folders_and_reruns_the_rest(tmp_path):
    specs = [RunSpec(seed=seed, out=str(tmp_path / f"seed{seed}"), **SMOKE) for seed in (0, 1)]
    run_specs(specs[:1], execution="serial")
    stamp = (tmp_path / "seed0" / "summary.json").stat().st_mtime_ns
    outcomes = run_specs(specs, execution="serial", resume=True)
    assert [o.status for o in outcomes] == ["skipped", "ok"]
    assert (tmp_path / "seed0" / "summary.json").stat().st_mtime_ns == stamp
    assert engine.is_complete(tmp_path / "seed1") and not engine.is_complete(tmp_path / "x")


@pytest.mark.parametrize("kwargs, message", [
    (dict(execution="threads"), "--execution must be one of serial, process, dask"),
    (dict(execution="serial", workers=0), "--workers must be >= 1"),
    (dict(execution="process", scheduler="tcp://host:8786"), "--scheduler needs --execution"),
])
def test_bad_execution_settings_are_config_errors(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        run_specs([RunSpec(**SMOKE)], **kwargs)
