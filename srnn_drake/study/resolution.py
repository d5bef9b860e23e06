"""Resolution study: E1 on the kinematic backend at n = 15, 30, 60 (docs/scale.md).

Does the loop still adapt at finer grids, and does the inhibited area shrink
toward the obstacle? Regenerate the table with

    python -m srnn_drake.study.resolution --grids 15,30,60 --seeds 0-4

Definitions (the same for every n):

- **inhibited area**: the workspace area of the neurons whose mean incoming
  weight change (the weight-change figure's field) is at or below
  ``fraction`` (default 0.5) of its most negative value, each neuron counting
  for one grid cell (spacing^2, normalized units^2). Reported relative to the
  obstacles' area (pi r^2) and to the area the tool's centre cannot enter
  (pi (r + tool radius)^2).
- **kernel scaling**: ``network.recurrent_width`` is in grid spacings.
  "workspace" keeps the transition kernel's width in the workspace (2
  spacings of the 15-grid: 2 (n - 1) / 14 spacings), so plans move as fast
  as at n = 15; "spacings" keeps 2 spacings (plans move (n - 1) / 14 times
  slower). ``learner.responsibility_width`` (1.5 spacings) is not scaled in
  either: the learning resolution is what the grid refines. "scaled" keeps
  both widths in the workspace and multiplies eta by s^4, s = (n - 1) / 14
  (see :func:`scaled_network`): the n = 15 network, sampled more finely.
  Everything else is in workspace units or steps.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import TYPE_CHECKING

import numpy as np

from srnn_drake.study import tables
from srnn_drake.study.engine import RunSpec, require_ok, run_specs
from srnn_drake.study.tables import median, number

if TYPE_CHECKING:
    from srnn_drake.backends.result import RunResult

KERNELS = ("workspace", "spacings", "scaled")


def inhibited_area(incoming_change: np.ndarray, n: int, fraction: float = 0.5) -> float:
    """Area (normalized units^2) of the neurons at or below ``fraction`` x the minimum change."""
    lowest = float(np.min(incoming_change))
    if lowest >= 0.0:
        return 0.0
    spacing = 2.0 / (n - 1)
    return float(np.count_nonzero(incoming_change <= fraction * lowest)) * spacing ** 2


def scenario_text(n: int, kernel: str) -> str:
    """The YAML override of one grid size under one kernel scaling."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {KERNELS}, got {kernel!r}")
    if kernel == "scaled":
        return scaled_network(n)
    width = 2.0 * (n - 1) / 14.0 if kernel == "workspace" else 2.0
    return f"{{network: {{grid_size: {n}, recurrent_width: {width:.6g}}}}}"


def scaled_network(n: int, base: int = 15) -> str:
    """The n x n network that behaves like the default ``base`` one in the workspace.

    Both widths given in grid spacings (the transition kernel's and the
    learning responsibilities') keep their workspace size, and eta grows as
    s^4 with s = (n - 1) / (base - 1): responsibilities spread over s^2 times
    more neurons, so each is s^2 times smaller and a pair's product s^4 times.
    """
    from srnn_drake.core.params import LearnerParams, NetworkParams, PRESETS

    s = (n - 1) / (base - 1)
    network, learner = NetworkParams(), LearnerParams()
    preset = PRESETS[learner.preset]
    return (f"{{network: {{grid_size: {n}, recurrent_width: {network.recurrent_width * s:.6g}}}, "
            f"learner: {{responsibility_width: {preset['responsibility_width'] * s:.6g}, "
            f"eta: {preset['eta'] * s ** 4:.6g}}}}}")


def make_specs(grid_sizes, seeds, kernel: str = "workspace", duration: float = 400.0,
               fraction: float = 0.5, band: bool = False) -> list[RunSpec]:
    """E1 at every grid size and seed under one kernel scaling (band: first seed only)."""
    return [RunSpec(scenario="e1", overrides=(scenario_text(n, kernel),), seed=s,
                    duration=duration, label=f"{kernel},n={n}",
                    tags={"n": n, "kernel": kernel, "fraction": fraction,
                          "band": band and s == seeds[0]})
            for n in grid_sizes for s in seeds]


def measure(spec: RunSpec, result: RunResult) -> dict:
    """One kinematic E1 run's row: acceptance metrics, inhibited area, costs."""
    from srnn_drake.core.weights import storage_of
    from srnn_drake.study.evaluation import acceptance_metrics

    n, scenario = spec.tags["n"], result.scenario
    area = inhibited_area(result.incoming_change, n, spec.tags["fraction"])
    obstacle = sum(math.pi * o.radius ** 2 for o in scenario.obstacles)
    blocked = sum(math.pi * (o.radius + scenario.tool_radius) ** 2 for o in scenario.obstacles)
    row = {"n": n, "seed": spec.seed, "kernel": spec.tags["kernel"],
           "recurrent_width": scenario.network.recurrent_width,
           "storage": storage_of(scenario.network)}
    row.update(acceptance_metrics(result.summary))
    row.update({"inhibited_area": area, "obstacle_area": obstacle, "blocked_area": blocked,
                "inhibited_over_obstacle": area / obstacle if obstacle else None,
                "inhibited_over_blocked": area / blocked if blocked else None,
                "plan_ms_median": result.summary["plan_ms_median"],
                "learn_ms_median": result.summary["learn_ms_median"]})
    if spec.tags["band"]:
        from srnn_drake.bench.core import band_report
        row["band_untrained"] = band_report(result.srnn, result.initial_weights)
        row["band_trained"] = band_report(result.srnn, result.weights)
    return row


def run_study(grid_sizes, seeds, kernel: str = "workspace", duration: float = 400.0,
              workers: int = 2, fraction: float = 0.5, band: bool = False) -> list[dict]:
    """The rows of every (grid size, seed) run, in that order."""
    specs = make_specs(grid_sizes, seeds, kernel, duration, fraction, band)
    return require_ok(run_specs(specs, measure,
                                execution="process" if workers > 1 else "serial",
                                workers=workers, desc="resolution"))


#: Columns of the table: (title, row key, decimals of its median).
COLUMNS = (("collisions (median)", "collisions", 1),
           ("adaptation s (median)", "adaptation_time_s", 1),
           ("via points (median)", "via_points_reached", 0),
           ("inhibited / obstacle", "inhibited_over_obstacle", 2),
           ("inhibited / blocked", "inhibited_over_blocked", 2),
           ("plan ms", "plan_ms_median", 2), ("learn ms", "learn_ms_median", 2))


def format_table(rows: list[dict]) -> str:
    """One Markdown line per (kernel, n): medians over seeds."""
    header = ["kernel", "n", "storage", "seeds", "collision-free last 300 s",
              *(title for title, _, _ in COLUMNS)]
    lines = []
    for kernel, n in sorted({(r["kernel"], r["n"]) for r in rows}):
        group = [r for r in rows if r["kernel"] == kernel and r["n"] == n]
        lines.append([kernel, n, group[0]["storage"], len(group),
                      tables.count([r["stopped_for_good"] for r in group]),
                      *(number(median(r[key] for r in group), digits)
                        for _, key, digits in COLUMNS)])
    return tables.markdown_table(header, lines)


def main(argv: list[str] | None = None) -> int:
    """The study's command line (see the module docstring)."""
    from srnn_drake.cli import parse_seeds

    p = argparse.ArgumentParser(prog="python -m srnn_drake.study.resolution", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--grids", default="15,30,60")
    p.add_argument("--seeds", default="0-4")
    p.add_argument("--kernel", default="workspace", help="workspace, spacings or both")
    p.add_argument("--duration", type=float, default=400.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--fraction", type=float, default=0.5)
    p.add_argument("--band", action="store_true",
                   help="also report the band's far mass and TV for the first seed")
    p.add_argument("--json", help="also write the rows to this JSON file")
    args = p.parse_args(argv)
    kernels = KERNELS if args.kernel == "both" else (args.kernel,)
    grids = [int(g) for g in args.grids.split(",")]
    rows = []
    for kernel in kernels:
        rows += run_study(grids, parse_seeds(args.seeds), kernel, args.duration, args.workers,
                          args.fraction, args.band)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
