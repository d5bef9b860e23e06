"""Reachability of 3-D boxes in front of the arm (issue 25, step 1).

Maps which points of the workspace square, extended along its normal (world
+x by default), the station's own IK reaches with margin (srnn_drake/station/
reach.py: tracker tolerances, 5 deg from every joint limit, 1 cm between arm
geometries), picks the deepest box whose 15 x 15 x n grid at the plane
grid's spacing (2/14 units) is reachable everywhere, and writes

- ``docs/threed_reachability.png``: slices at several depths (joint margin,
  unreachable points marked) and the per-depth summary;
- ``docs/threed_reachability.csv``: one row per depth of the map.

Run (about a minute on one core)::

    DRAKE_ALLOW_NETWORK=none MPLBACKEND=Agg PYTHONPATH=. \\
        python examples/reachability_map.py
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from srnn_drake.station.config import StationConfig
from srnn_drake.station.reach import (GRID_SPACING, ReachMap, ReachTools, box_grid_depths,
                                      lowest_arm_z, reach_map, reachable_interval)

DOCS = Path(__file__).resolve().parents[1] / "docs"


def summary_rows(reach: ReachMap) -> list[dict[str, float | int | str]]:
    """One row per depth: reachable counts and the worst margins."""
    ws = reach.workspace
    rows = []
    for j, d in enumerate(reach.depths):
        ik_ok = reach.ik_ok[:, j]
        margin = np.degrees(reach.joint_margin[ik_ok, j])
        bind = reach.binding_joint[ik_ok, j]
        worst = int(np.argmin(margin)) if margin.size else -1
        rows.append({
            "depth_units": round(float(d), 4),
            "depth_m": round(float(ws.to_metres(d)), 4),
            "plane_x_m": round(float(ws.center[0] + ws.to_metres(d) * ws.normal[0]), 4),
            "points": int(reach.plane.shape[0]),
            "ik_ok": int(ik_ok.sum()),
            "reachable_with_margin": int(reach.reachable[:, j].sum()),
            "min_joint_margin_deg": round(float(margin.min()), 2) if margin.size else "",
            "binding_joint": f"q{bind[worst] + 1}" if margin.size else "",
            "min_self_distance_mm": round(1000 * float(reach.self_distance[:, j].min()), 1),
            "max_speed_ratio": round(float(reach.speed_ratio[ik_ok, j].max()), 3)
            if ik_ok.any() else "",
            "max_position_error_um": round(1e6 * float(reach.position_error[ik_ok, j].max()), 3)
            if ik_ok.any() else "",
        })
    return rows


def plot(reach: ReachMap, box: tuple[float, float] | None, grid_depths: np.ndarray,
         path: Path) -> None:
    """Slices at several depths plus the per-depth summary, into ``path``."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize

    ws, rules = reach.workspace, reach.rules
    n = int(round(np.sqrt(reach.plane.shape[0])))
    far = box[1] if box is not None else 0.0
    targets = [-1 / 7, -1 / 14, 0.0, far / 2, far, far + 1 / 28, far + 2 / 7, reach.depths[-1]]
    picks = np.unique([int(np.argmin(np.abs(reach.depths - d))) for d in targets])[:8]
    fig = plt.figure(figsize=(16, 9.5))
    norm = Normalize(0, 20)
    cmap = plt.get_cmap("viridis")
    for k, j in enumerate(picks):
        ax = fig.add_subplot(3, 4, k + 1)
        margin = np.degrees(np.where(reach.ik_ok[:, j], reach.joint_margin[:, j], 0.0))
        img = ax.imshow(margin.reshape(n, n).T, origin="lower", extent=(-1, 1, -1, 1),
                        cmap=cmap, norm=norm)
        bad = ~reach.reachable[:, j]
        ax.plot(reach.plane[bad, 0], reach.plane[bad, 1], "rx", ms=5)
        d = reach.depths[j]
        ax.set_title(f"d = {d:+.3f} u ({100 * ws.to_metres(d):+.1f} cm)"
                     f": {int((~bad).sum())}/{bad.size}", fontsize=9)
        ax.set_xticks([-1, 0, 1])
        ax.set_yticks([-1, 0, 1])
        if k % 4 == 0:
            ax.set_ylabel("v (up)")
        if k >= 4:
            ax.set_xlabel("u (world +y)")
    fig.subplots_adjust(hspace=0.45, right=0.88)
    fig.colorbar(img, cax=fig.add_axes([0.9, 0.42, 0.012, 0.45]),
                 label="smallest joint-limit margin (deg); x = not reachable with margin")
    slices = list(fig.axes)
    ax = fig.add_subplot(3, 3, 7)
    frac = reach.reachable.mean(axis=0)
    ax.plot(reach.depths, 100 * frac, "k.-")
    ax.set_ylabel("% of 15x15 reachable")
    ax.set_xlabel("depth d (normalized units; + = away from the robot)")
    ax.set_ylim(0, 105)
    ax = fig.add_subplot(3, 3, 8)
    margin = np.where(reach.ik_ok, np.degrees(reach.joint_margin), np.nan)
    ax.plot(reach.depths, np.nanmin(margin, axis=0), "b.-",
            label="min joint margin (IK-converged points)")
    ax.axhline(np.degrees(rules.joint_margin), color="r", ls="--", label="rule (5 deg)")
    ax.set_ylabel("deg")
    ax.set_xlabel("depth d (normalized units)")
    for a in [a for a in fig.axes if a not in slices]:
        if box is not None:
            a.axvspan(*box, color="g", alpha=0.15, label="all reachable")
        for d in grid_depths:
            a.axvline(d, color="g", lw=0.8)
    ax.legend(fontsize=8)
    ax = fig.add_subplot(3, 3, 9)
    ratio = np.where(reach.ik_ok & np.isfinite(reach.speed_ratio), reach.speed_ratio, np.nan)
    ax.plot(reach.depths, np.nanmax(ratio, axis=0), "m.-", label="worst joint speed / limit")
    ax.axhline(rules.speed_fraction, color="r", ls="--", label="rule")
    ax.set_ylim(0, 2.5)
    ax.set_xlabel(f"depth d (units); tool at {rules.tool_speed} m/s")
    if box is not None:
        ax.axvspan(*box, color="g", alpha=0.15)
    ax.legend(fontsize=8)
    fig.suptitle(f"Reachability with the station's ToolIk: {n}x{n} square "
                 f"(centre {ws.center}, {200 * ws.half_size:.0f} cm) along the normal "
                 f"{ws.normal.round(3).tolist()}; green lines: chosen grid layers", fontsize=11)
    fig.savefig(path, dpi=90)
    plt.close(fig)


#: Candidate squares (half size m, centre z m) for ``--candidates``; centre x 0.55, y 0.
CANDIDATES = [(0.30, 0.60), (0.30, 0.55), (0.30, 0.50), (0.30, 0.45),
              (0.25, 0.55), (0.25, 0.50), (0.25, 0.45),
              (0.20, 0.55), (0.20, 0.50), (0.20, 0.45), (0.20, 0.40), (0.20, 0.35)]


def candidates(grid: int, far: float, step: float) -> list[dict[str, float | int | str]]:
    """For each candidate square: the reachable depth interval and its grid."""
    rows = []
    for half_size, z in CANDIDATES:
        config = StationConfig()
        config.workspace.center = [0.55, 0.0, z]
        config.workspace.half_size = half_size
        ws = config.workspace
        depths = step * np.arange(-1, int(round(far / step)) + 1)
        tools = ReachTools(config)
        reach = reach_map(depths, tools=tools, grid=grid, stop_after=2)
        box = reachable_interval(reach)
        layers = box_grid_depths(box) if box is not None else np.zeros(0)
        rows.append({
            "square_cm": round(200 * half_size), "centre_z_m": z,
            "depth_units": "none" if box is None else f"[{box[0]:.3f}, {box[1]:.3f}]",
            "depth_cm": "none" if box is None else
            f"[{100 * ws.to_metres(box[0]):.1f}, {100 * ws.to_metres(box[1]):.1f}]",
            "layers": int(layers.size),
            "plane_reachable": f"{int(reach.reachable[:, 1].sum())}/{reach.plane.shape[0]}",
            "lowest_arm_z_m": "" if box is None else round(lowest_arm_z(
                tools, reach.q[:, (reach.depths >= box[0]) & (reach.depths <= box[1])]), 3),
            "seconds": round(reach.seconds, 1)})
        print(rows[-1], flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Computes the map, chooses the box, writes the figure and the CSV."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=15, help="plane grid n (n x n)")
    parser.add_argument("--near", type=float, default=-2 / 7, help="nearest depth (units)")
    parser.add_argument("--far", type=float, default=6 / 7, help="farthest depth (units)")
    parser.add_argument("--step", type=float, default=1 / 28, help="map depth step (units)")
    parser.add_argument("--center", type=float, nargs=3, default=None,
                        help="workspace centre (m), default the station's")
    parser.add_argument("--half-size", type=float, default=None, help="m per unit")
    parser.add_argument("--out", type=Path, default=DOCS / "threed_reachability")
    parser.add_argument("--layers", type=int, default=None,
                        help="at most this many depth layers (default: as many as fit)")
    parser.add_argument("--candidates", action="store_true",
                        help="only the table of candidate squares (CANDIDATES), "
                        "depths -step..far at --step, into <out>_candidates.csv")
    args = parser.parse_args(argv)
    if args.candidates:
        rows = candidates(args.grid, args.far, args.step)
        path = args.out.parent / (args.out.name + "_candidates.csv")
        with open(path, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        print("| square (cm) | centre z (m) | depth (units) | depth (cm) | layers at 2/14 "
              "| plane reachable | lowest arm z (m) | map (s) |")
        print("|---|---|---|---|---|---|---|---|")
        for r in rows:
            print("| " + " | ".join(str(v) for v in r.values()) + " |")
        return 0
    config = StationConfig()
    if args.center is not None:
        config.workspace.center = list(args.center)
    if args.half_size is not None:
        config.workspace.half_size = args.half_size
    tools = ReachTools(config)
    count = int(round((args.far - args.near) / args.step)) + 1
    depths = args.near + args.step * np.arange(count)
    depths[np.argmin(np.abs(depths))] = 0.0
    reach = reach_map(depths, tools=tools, grid=args.grid)
    box = reachable_interval(reach)
    grid_depths = box_grid_depths(box) if box is not None else np.zeros(0)
    if args.layers is not None:
        grid_depths = grid_depths[:args.layers]
    check = (reach_map(grid_depths, tools=tools, grid=args.grid)
             if grid_depths.size else None)
    rows = summary_rows(reach)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(reach, box, grid_depths, args.out.with_suffix(".png"))
    ws = config.workspace
    print(f"map: {reach.solves} solves in {reach.seconds:.1f} s "
          f"({1e3 * reach.seconds / reach.solves:.2f} ms per point, "
          f"{reach.iterations.mean():.1f} IK iterations on average)")
    print("| d (units) | d (cm) | IK ok | reachable with margin | min joint margin (deg) "
          "| binding | min self distance (mm) | worst joint speed / limit |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['depth_units']:+.3f} | {100 * r['depth_m']:+.1f} "
              f"| {r['ik_ok']}/{r['points']} "
              f"| {r['reachable_with_margin']}/{r['points']} | {r['min_joint_margin_deg']} "
              f"| {r['binding_joint']} | {r['min_self_distance_mm']} "
              f"| {r['max_speed_ratio']} |")
    if box is None:
        print("no depth interval around the plane is reachable everywhere")
        return 1
    print(f"every point reachable with margin for d in [{box[0]:+.4f}, {box[1]:+.4f}] units "
          f"= [{100 * ws.to_metres(box[0]):+.1f}, {100 * ws.to_metres(box[1]):+.1f}] cm "
          f"(map step {args.step:.4f} units)")
    centre = 0.5 * (grid_depths[0] + grid_depths[-1])
    half = 0.5 * (grid_depths[-1] - grid_depths[0])
    print(f"grid at spacing {GRID_SPACING:.4f} units: n = {grid_depths.size} layers "
          f"(at most {box_grid_depths(box).size} fit) at d = "
          f"{np.round(grid_depths, 4).tolist()}; half-extent {half:.4f} units "
          f"({100 * ws.to_metres(half):.2f} cm), centre offset {centre:+.4f} units "
          f"({100 * ws.to_metres(centre):+.2f} cm)")
    assert check is not None
    print(f"check of that grid: {int(check.reachable.sum())}/{check.reachable.size} reachable "
          f"with margin, min joint margin {np.degrees(check.joint_margin.min()):.2f} deg, "
          f"min self distance {1000 * check.self_distance.min():.1f} mm "
          f"worst joint speed / limit {check.speed_ratio.max():.3f} "
          f"({' / '.join(tools.collision.closest_pair(check.q))}), lowest arm surface "
          f"z {lowest_arm_z(tools, check.q):.3f} m, {check.seconds:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
