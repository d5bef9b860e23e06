"""examples/custom_scenario.py: a Python-written scenario on both backends."""

import re
from pathlib import Path

from srnn_drake import load_scenario


def numbers(line: str) -> list[float]:
    return [float(n) for n in re.findall(r"-?\d+\.?\d*", line)]


def test_kinematic_run_learns_both_obstacles_and_writes_a_rerunnable_folder(
        tmp_path, run_example):
    run = run_example("custom_scenario.py", "--duration", "120", "--out", "triangle")
    assert run.returncode == 0, run.stderr
    head, first, second, folder = run.stdout.strip().splitlines()
    segments, colliding, reached, per_min, skipped, laps = numbers(head)
    assert head.startswith("kinematic:") and segments == 150  # 120 s / 0.8 s
    assert reached >= 9 and per_min == reached / 2  # per minute of 2 minutes
    assert skipped <= 2 and laps >= 3  # seed 0 stalls twice, each for the 30 s timeout
    for line in (first, second):
        collisions, hits, last_hit = numbers(line)[-3:]
        # Met, then avoided: no plan enters the obstacle after the first minute.
        assert 1 <= collisions <= 5 and last_hit < 75
    assert colliding == numbers(first)[-3] + numbers(second)[-3]
    scenario = load_scenario(filename=str(tmp_path / folder / "scenario.yaml"))
    assert scenario.via_points == [[-0.6, -0.5], [0.6, -0.5], [0.0, 0.6]]
    assert [o.center for o in scenario.obstacles] == [[0.0, -0.5], [0.3, 0.05]]


def test_drake_backend_meets_the_first_obstacle(run_example):
    run = run_example("custom_scenario.py", "--backend", "drake", "--duration", "8")
    assert run.returncode == 0, run.stderr
    head, first, _ = run.stdout.strip().splitlines()
    assert head.startswith("drake: 10 segments") and numbers(first)[-3] >= 1


def test_bad_seed_is_a_one_line_error_before_anything_runs(tmp_path, run_example):
    run = run_example("custom_scenario.py", "--seed", "-1", "--out", "triangle")
    assert run.returncode == 2 and "random_seed must be an integer" in run.stderr
    assert list(tmp_path.iterdir()) == []


def test_kinematic_run_from_the_repository_root(tmp_path, run_example):
    root = Path(__file__).resolve().parents[2]
    run = run_example("custom_scenario.py", "--duration", "8", "--out",
                      str(tmp_path / "triangle"), cwd=root)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("kinematic: 10 segments")
    assert (tmp_path / "triangle" / "scenario.yaml").is_file()
