import csv
import json

import pytest

from srnn_drake.study import sweep
from srnn_drake.cli import main
from srnn_drake.core.errors import ConfigError
from srnn_drake.scenario import apply_overrides, load_scenario
from srnn_drake.study.sweep import SweepRun, SweepSettings


def test_vary_expands_to_the_cross_product_with_dotted_keys():
    vary = sweep.parse_vary(["learner.replays=1,5,20", "planner.samples=10,40"])
    runs = sweep.expand(["full", "no_learning"], vary, [0, 1])
    assert len(runs) == 2 * 3 * 2 * 2
    assert len({(r.label, r.seed) for r in runs}) == len(runs)
    assert SweepRun("full", (("learner.replays", "5"), ("planner.samples", "10")), 0) in runs
    assert runs[0].label == "full,learner.replays=1,planner.samples=10"
    # No --vary: one run per condition and seed.
    assert len(sweep.expand(["full"], [], [3, 4])) == 2


def test_varied_values_reach_the_scenario():
    run = SweepRun("no_replay", (("learner.replays", "5"), ("network.grid_size", "20")), 0)
    scenario = apply_overrides(load_scenario(scenario_name="e1"), run.overrides())
    assert scenario.learner.replays == 5  # the varied value wins over the condition's 1
    assert scenario.learner.replay_mode == "sampled"
    assert scenario.network.grid_size == 20
    default = load_scenario(scenario_name="e1")
    assert scenario.network.recurrent_gain == default.network.recurrent_gain


@pytest.mark.parametrize("item, message", [
    ("learner.replay=1,2", "learner has no field 'replay'"),
    ("learnr.replays=1", "the scenario has no field 'learnr'"),
    ("learner=1", "names a whole section"),
    ("random_seed.x=1", "random_seed has no fields"),
    ("learner.replays", "must look like KEY=V1,V2"),
    ("learner.replays=1,,2", "must look like KEY=V1,V2"),
])
def test_bad_vary_keys_are_named(item, message):
    with pytest.raises(ConfigError, match=message):
        sweep.parse_vary([item])


def test_unknown_condition_is_rejected():
    with pytest.raises(ConfigError, match="unknown condition"):
        sweep.expand(["fulll"], [], [0])


def test_aggregation_of_fake_run_folders(tmp_path, fake_run):
    for seed, (collisions, adaptation, throughput) in enumerate(
            [(2, 1.0, 14.0), (4, 3.0, 12.0), (3, 2.0, 13.0), (5, None, 11.0)]):
        fake_run(tmp_path, SweepRun("full", (), seed), collisions, adaptation, throughput)
    fake_run(tmp_path, SweepRun("no_learning", (), 0), 400, 390.0, 3.0)
    failed = SweepRun("astar", (), 0)
    failed.error_file(tmp_path).parent.mkdir(parents=True)
    failed.error_file(tmp_path).write_text(json.dumps(
        {"label": "astar", "seed": 0, "error": "RuntimeError: boom"}))

    sweep.write_manifest(tmp_path, SweepSettings("e1", None, "kinematic", None, None),
                         "srnn-drake sweep ...")
    rows = sweep.write_results(tmp_path)
    assert [(r["label"], r["seed"], r["status"]) for r in rows] == [
        ("astar", 0, "failed"), ("full", 0, "ok"), ("full", 1, "ok"), ("full", 2, "ok"),
        ("full", 3, "ok"), ("no_learning", 0, "ok")]
    with open(tmp_path / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert table[1]["per_obstacle.0.adaptation_time_s"] == "1.0"
    assert table[1]["detours.left"] == "3"
    assert table[0]["error"] == "RuntimeError: boom"
    text = (tmp_path / "table.md").read_text()
    full = next(line for line in text.splitlines() if line.startswith("| full "))
    # collisions 2, 3, 4, 5: median 3.5, IQR [2.75, 4.25]; adaptation over the
    # three runs that have one: 2.00 [1.50, 2.50].
    assert "| 4 / 0 |" in full
    assert "4 [3, 4]" in full  # rounded to whole segments
    assert "2.00 [1.50, 2.50]" in full
    assert "| astar | 0 / 1 |" in text
    order = [line.split("|")[1].strip() for line in text.splitlines()
             if line.startswith("| ") and " / " in line.split("|")[2]
             and "runs ok" not in line]
    assert order == ["full", "no_learning", "astar"]
    assert "40.0 [40.0, 40.0]" in full  # real-time factor = sim / wall time
    assert "srnn-drake sweep ..." in text


def test_a_failed_run_is_recorded_and_does_not_raise(tmp_path, monkeypatch):
    import srnn_drake.run as run_module

    def broken(scenario, backend):
        raise RuntimeError("simulated failure")

    monkeypatch.setattr(run_module, "run_backend", broken)
    run = SweepRun("full", (), 0)
    settings = SweepSettings("smoke", None, "kinematic", None, None)
    status = sweep.run_one(run, settings, str(tmp_path))
    assert status["status"] == "failed" and "simulated failure" in status["error"]
    error = json.loads(run.error_file(tmp_path).read_text())
    assert "simulated failure" in error["traceback"]
    assert not run.folder(tmp_path).exists()


def test_complete_runs_are_skipped_without_starting_a_cluster(tmp_path, fake_run):
    run = SweepRun("full", (), 0)
    fake_run(tmp_path, run, 2, 1.0, 14.0)
    settings = SweepSettings("smoke", None, "kinematic", None, None)
    seen = []
    assert sweep.run_sweep([run], settings, tmp_path, scheduler="tcp://nowhere:1",
                           progress=lambda done, total: seen.append((done, total))) == []
    assert seen == [(1, 1)]


def test_a_folder_holds_one_sweep_and_every_command_that_added_to_it(tmp_path):
    sweep.write_manifest(tmp_path, SweepSettings("e1", None, "kinematic", None, None), "a")
    sweep.write_manifest(tmp_path, SweepSettings("e1", None, "kinematic", None, None), "b")
    sweep.write_manifest(tmp_path, SweepSettings("e1", None, "kinematic", None, None), "a")
    assert sweep.manifest_commands(sweep.read_manifest(tmp_path)) == ["a", "b"]
    with pytest.raises(ConfigError, match="holds another sweep .*backend"):
        sweep.write_manifest(tmp_path, SweepSettings("e1", None, "drake", None, None), "c")


def test_two_run_sweep_on_a_local_cluster_then_resume(tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    out = tmp_path / "sweep"
    args = ["sweep", "--scenario", "smoke", "--seeds", "0", "--conditions", "full",
            "--vary", "learner.replays=1,5", "--backend", "kinematic", "--out", str(out)]
    assert main(args) == 0
    folders = sorted(out.glob("runs/*/seed0"))
    assert [f.parent.name for f in folders] == ["full,learner.replays=1",
                                                "full,learner.replays=5"]
    summaries = [json.loads((f / "summary.json").read_text()) for f in folders]
    assert all(s["complete"] for s in summaries)
    assert {json.loads((f / "sweep_run.json").read_text())["varied"]["learner.replays"]
            for f in folders} == {"1", "5"}
    with open(out / "results.csv") as f:
        assert len(list(csv.DictReader(f))) == 2
    stamps = [(f / "summary.json").stat().st_mtime_ns for f in folders]
    capsys.readouterr()
    assert main(args) == 0  # resume: nothing left to run
    assert [(f / "summary.json").stat().st_mtime_ns for f in folders] == stamps
    assert "srnn-drake sweep --scenario smoke --seeds 0" in (out / "table.md").read_text()


def test_cli_reports_a_bad_vary_key_on_one_line(tmp_path, capsys):
    code = main(["sweep", "--seeds", "0", "--vary", "learner.nope=1", "--out",
                 str(tmp_path / "x")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("srnn-drake: error: --vary key 'learner.nope'") and "\n" not in err
    assert not (tmp_path / "x").exists()


def test_model_from_chains_the_network_model_and_the_baseline_map(tmp_path, fake_run):
    network = fake_run(tmp_path, SweepRun("full", (), 0), 2, 1.0, 14.0)
    (network / "model.npz").write_bytes(b"x")
    baseline = fake_run(tmp_path, SweepRun("astar", (), 0), 3, 4.0, 17.0)
    (baseline / "occupancy.npz").write_bytes(b"x")
    assert sweep.source_model(SweepRun("full", (), 0), tmp_path) == network / "model.npz"
    assert sweep.source_model(SweepRun("astar", (), 0), tmp_path) == baseline / "occupancy.npz"
    with pytest.raises(ConfigError, match="no complete run"):
        sweep.source_model(SweepRun("full", (), 1), tmp_path)


def test_sweep_without_dask_in_this_process(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--scenario", "smoke", "--seeds", "0,1", "--duration", "2.4",
                 "--execution", "serial", "--out", str(out)]) == 0
    assert sorted(f.name for f in out.glob("runs/full/seed*")) == ["seed0", "seed1"]
    assert "| full | 2 / 0 |" in (out / "table.md").read_text()


def test_a_scheduler_without_dask_execution_is_refused_before_writing(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--seeds", "0", "--execution", "process", "--scheduler",
                 "tcp://host:8786", "--out", str(out)]) == 2
    assert "--scheduler needs --execution dask" in capsys.readouterr().err
    assert not out.exists()
