"""A scenario written in Python: three via points, two obstacles, run on either backend.

The scenario is the same dataclass the YAML files load into; ``validate``
checks every field before anything runs. With ``--out`` the run folder is
written, and ``srnn-drake run --scenario-file OUT/scenario.yaml`` reruns it.
On this layout the arm can stall in front of an obstacle for half a minute
(seed 0: twice in two minutes on the kinematic backend); the default
``via_timeout`` (30 s) then gives that via point up and moves on, which the
output counts.

    python examples/custom_scenario.py --duration 120 [--backend drake] [--out runs/triangle]
"""
import argparse
from pathlib import Path

from srnn_drake import Scenario
from srnn_drake.backends.drake import run_drake
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.run_folder import check_output_folder, write_run_folder

# Normalized workspace units: the square [-1, 1]^2 (1 unit = 0.30 m on the robot).
TRIANGLE = [[-0.6, -0.5], [0.6, -0.5], [0.0, 0.6]]
OBSTACLES = [Obstacle(center=[0.0, -0.5], radius=0.15),   # on the bottom edge
             Obstacle(center=[0.3, 0.05], radius=0.12)]   # on the right edge


def make_scenario(duration: float, seed: int) -> Scenario:
    """The triangle layout; every other field keeps its documented default."""
    return Scenario(description="triangle of via points, two unknown obstacles",
                    random_seed=seed, simulation_duration=duration, via_points=TRIANGLE,
                    obstacles=OBSTACLES)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", choices=("kinematic", "drake"), default="kinematic")
    parser.add_argument("--duration", type=float, default=120.0, help="simulated seconds")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, help="write the run folder here")
    args = parser.parse_args()
    scenario = make_scenario(args.duration, args.seed)
    try:
        scenario.validate()
        if args.out:
            check_output_folder(args.out, replace=False)
    except ConfigError as error:
        parser.error(str(error))  # one line, exit code 2
    result = run_drake(scenario) if args.backend == "drake" else run_kinematic(scenario)
    summary = result.summary
    print(f"{args.backend}: {summary['segments']} segments, {summary['collisions']} colliding, "
          f"{summary['via_points_reached']} via points reached "
          f"({summary['throughput_per_min']:.1f} / min), {summary['via_points_skipped']} "
          f"skipped, {summary['laps']} laps")
    for j, obstacle in enumerate(summary["per_obstacle"]):
        print(f"obstacle {j} at {OBSTACLES[j].center}: {obstacle['collisions']} colliding "
              f"segments, {obstacle['planned_hits']} plans into it, last at segment "
              f"{obstacle['last_planned_hit_segment']}")
    if args.out:
        print(write_run_folder(result, args.out))


if __name__ == "__main__":
    main()
