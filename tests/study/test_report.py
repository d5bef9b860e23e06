import pytest

from srnn_drake.study import sweep
from srnn_drake.cli import main
from srnn_drake.study.report import collision_curve
from srnn_drake.study.sweep import SweepRun, SweepSettings


def make_sweep(out, scenario, fake_run, obstacles=1):
    sweep.write_manifest(out, SweepSettings(scenario, None, "kinematic", None, None),
                         f"srnn-drake sweep --scenario {scenario} --out {out}")
    for seed in range(3):
        fake_run(out, SweepRun("full", (), seed), 2 + seed, 1.0 + seed, 14.0, obstacles)
        fake_run(out, SweepRun("no_learning", (), seed), 300 + seed, 380.0, 3.0, obstacles)
        fake_run(out, SweepRun("astar", (), seed), 5, 2.0, 12.0, obstacles)


def test_report_has_tables_figures_paper_numbers_and_the_command(tmp_path, fake_run):
    e1, e2, out = tmp_path / "e1", tmp_path / "e2", tmp_path / "report"
    make_sweep(e1, "e1", fake_run)
    make_sweep(e2, "e2", fake_run, obstacles=2)
    (e2 / "NOTES.md").write_text("Run before the tracker fix.\n")
    assert main(["report", str(e1), str(e2), "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert f"srnn-drake report {e1} {e2} --out {out}" in text
    assert f"srnn-drake sweep --scenario e1 --out {e1}" in text
    # The headline puts the paper's E1 numbers beside ours, in HEADLINE order.
    assert "| metric | the paper | full method | no learning | A* baseline |" in text
    assert ("| colliding experiences before adaptation | 7-9 | 3 [2, 4] | 301 [300, 302] "
            "| 5 [5, 5] |") in text
    assert "adaptation time for the new obstacle (s) | 4-5 |" in text
    assert "| via points per minute | – | 14.0 [14.0, 14.0] | 3.0 [3.0, 3.0] |" in text
    assert "| runs stuck at the end (no via point in 60 s) | no (its one run) | 0/3 |" in text
    assert "met after about 1 s" in text  # the E2 layout note
    assert "Per obstacle:" in text  # E2 has two obstacles
    assert "Run before the tracker fix." in text  # a sweep's NOTES.md
    for name in ("e1_boxes.png", "e1_curves.png", "e2_boxes.png", "e2_curves.png"):
        assert (out / "figures" / name).stat().st_size > 10_000
        assert f"figures/{name}" in text


def test_collision_curve_counts_colliding_segments(tmp_path, fake_run):
    folder = fake_run(tmp_path, SweepRun("full", (), 0), 3, 1.0, 14.0)
    # Collisions are segments 10, 11, 12, starting at 8.0, 8.8 and 9.6 s.
    curve = collision_curve(folder, [0.0, 8.0, 9.0, 100.0])
    assert curve.tolist() == [0.0, 1.0, 2.0, 3.0]


def test_report_of_a_folder_without_a_sweep_is_a_usage_error(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "is not a sweep folder" in capsys.readouterr().err


@pytest.mark.parametrize("folder", ["report"])
def test_report_defaults_to_the_first_sweep_folder(tmp_path, fake_run, folder):
    make_sweep(tmp_path / folder, "e1", fake_run)
    assert main(["report", str(tmp_path / folder)]) == 0
    assert (tmp_path / folder / "report.md").exists()


def test_recorded_commands_are_relative_to_the_folder_they_ran_from(tmp_path, fake_run,
                                                                      monkeypatch):
    monkeypatch.chdir(tmp_path)
    make_sweep(tmp_path / "runs" / "e1", "e1", fake_run)
    assert main(["report", str(tmp_path / "runs" / "e1"), "--out", str(tmp_path / "rep")]) == 0
    assert "    srnn-drake report runs/e1 --out rep\n" in (tmp_path / "rep" / "report.md").read_text()
    settings = SweepSettings("e2", str(tmp_path / "my.yaml"), "kinematic", 20.0,
                             str(tmp_path / "runs" / "e1"))
    command = settings.command([SweepRun("full", (), 0)], tmp_path / "runs" / "e2", ())
    assert command == ("srnn-drake sweep --scenario e2 --scenario-file my.yaml --seeds 0 "
                       "--conditions full --backend kinematic --duration 20 "
                       "--model-from runs/e1 --out runs/e2")


def test_report_adds_the_lifelong_study_and_e3_beside_the_baseline(tmp_path, fake_run):
    """--lifelong: the study's bars and medians, each SRNN condition beside A*; --e3 included."""
    from pathlib import Path

    e1, out = tmp_path / "e1", tmp_path / "report"
    make_sweep(e1, "e1", fake_run)
    study = Path(__file__).parents[2] / "docs" / "learning" / "lifelong_seeds_0-19.csv"
    e3 = tmp_path / "e3.md"
    e3.write_text("# E3, lifelong adaptation\n\n| run | seed |\n|---|---|\n| e3_moved | 0 |\n")
    assert main(["report", str(e1), "--out", str(out), "--lifelong", str(study),
                 "--e3", str(e3)]) == 0
    text = (out / "report.md").read_text()
    from srnn_drake.core.files import portable_path

    assert f"--lifelong {portable_path(study)} --e3 {portable_path(e3)}" in text
    assert "## Lifelong learning: crowded, held-out and E3 layouts beside the A* baseline" in text
    for layout in ("crowd_corner", "crowd_apex", "crowd_gap", "crowd_via_near", "crowd_centre",
                   "heldout_0"):
        assert f"| {layout} vs astar |" in text, layout  # the bar, per condition
        assert f"| {layout} | astar |" in text and f"| {layout} | default |" in text
    assert "| e3_via_at_old: reached within 30 s" in text
    assert "\n## E3, lifelong adaptation\n" in text  # its heading one level down


def test_report_lifelong_and_e3_inputs_that_do_not_exist_are_one_line_errors(tmp_path, fake_run,
                                                                             capsys):
    e1 = tmp_path / "e1"
    make_sweep(e1, "e1", fake_run)
    assert main(["report", str(e1), "--lifelong", str(tmp_path / "none.csv")]) == 2
    assert "--lifelong" in capsys.readouterr().err
    assert main(["report", str(e1), "--e3", str(tmp_path / "none.md")]) == 2
    assert "--e3" in capsys.readouterr().err


def test_report_of_the_lifelong_study_alone_needs_an_out_folder(tmp_path, capsys):
    from pathlib import Path

    study = Path(__file__).parents[2] / "docs" / "learning" / "lifelong_seeds_0-19.csv"
    assert main(["report", "--lifelong", str(study)]) == 2
    assert "--out is required" in capsys.readouterr().err
    assert main(["report", "--lifelong", str(study), "--out", str(tmp_path / "r")]) == 0
    text = (tmp_path / "r" / "report.md").read_text()
    assert "| crowd_corner vs astar |" in text and "Headline" not in text
