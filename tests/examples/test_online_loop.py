"""examples/online_loop.py: one AdvanceTo of E1, a figure, a replay and the summary."""

import json
from pathlib import Path

from matplotlib.image import imread

ROOT = Path(__file__).resolve().parents[2]


def test_short_e1_run_collides_learns_and_writes_its_figure_and_replay(tmp_path, run_example):
    # Meshcat is a localhost server: allow it, still no package downloads.
    run = run_example("online_loop.py", "--duration", "16", "--plot", "loop.png",
                      "--html", "replay.html", network="meshcat")
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["segments"] == 20 and summary["sim_time_s"] == 16.0  # 16 s / 0.8 s
    # E1's obstacle is met on the second edge, within the first 10 s.
    assert 1 <= summary["collisions"] <= summary["learning_segments"] <= 20
    assert summary["via_points_reached"] >= 2
    assert summary["max_penetration_mm"] < 5.0
    assert imread(tmp_path / "loop.png").shape[:2] == (450, 1500)
    assert len((tmp_path / "replay.html").read_text()) > 1_000_000  # the viewer is inlined


def test_meshcat_refused_by_the_network_policy_is_a_one_line_error(tmp_path, run_example):
    run = run_example("online_loop.py", "--duration", "1.6", "--html", "replay.html")
    assert run.returncode == 2
    assert run.stderr.strip().splitlines()[-1].startswith("online_loop.py: error: Meshcat")
    assert list(tmp_path.iterdir()) == []


def test_bad_duration_names_the_field(tmp_path, run_example):
    run = run_example("online_loop.py", "--duration", "0")
    assert run.returncode == 2 and "simulation_duration must be > 0" in run.stderr
    assert list(tmp_path.iterdir()) == []


def test_runs_from_the_repository_root_and_leaves_nothing_there(run_example):
    before = set(ROOT.iterdir())
    try:
        run = run_example("online_loop.py", "--duration", "0.8", cwd=ROOT)
        assert run.returncode == 0, run.stderr
        assert json.loads(run.stdout)["segments"] == 1
        assert set(ROOT.iterdir()) == before  # no online_loop.png left at the root
    finally:
        (ROOT / "online_loop.png").unlink(missing_ok=True)
