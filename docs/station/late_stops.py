"""Where and how close the plans of a sweep's runs pass their obstacles (docs/station.md,
"Late margin stops").

    python docs/station/late_stops.py SWEEP_RUNS_FOLDER [LATE_S]

SWEEP_RUNS_FOLDER holds run folders seed*/ (a sweep's runs/<condition>/, or runs of
``srnn-drake run`` side by side). Per run: every safety stop after LATE_S (default 100 s)
with the clearance of its plan (the polyline's closest approach of the tool centre to
the obstacle's surface, mm) and the side of the obstacle it happened on (degrees about
the obstacle's centre, 0 = +x); the closest approach of the plans after LATE_S; then
over all runs: the angles of the early stops, and the executed path (the 100 Hz tool
log) against its plan on the segments that pass within 60 mm without a stop.
"""

import sys
from pathlib import Path

import numpy as np
import yaml


def polyline_clearance(path: np.ndarray, center: np.ndarray, radius: float) -> float:
    """Smallest distance (normalized units) of the polyline ``path`` from the circle."""
    a, b = path[:-1], path[1:]
    ab = b - a
    length = np.maximum((ab * ab).sum(axis=1), 1e-300)
    s = np.clip(((center - a) * ab).sum(axis=1) / length, 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + s[:, None] * ab - center, axis=1)) - radius)


def run_report(folder: Path, late: float) -> tuple[list, list, list]:
    log = np.load(folder / "log.npz")
    scenario = yaml.safe_load((folder / "scenario.yaml").read_text())
    metres = 1000.0 * scenario["station"]["workspace"]["half_size"]
    obstacles = [(np.array(o["center"], float), float(o["radius"])) for o in scenario["obstacles"]]
    plans, executed, start = log["plan"], log["executed"], log["start_time"]
    stop_step, collided = log["stop_step"], log["collided_obstacle"]
    clear = np.array([min(polyline_clearance(p, c, r) for c, r in obstacles) for p in plans])
    early_angles, late_stops = [], []
    for i in np.flatnonzero(stop_step >= 0):
        center, radius = obstacles[max(int(collided[i]), 0)]
        offset = executed[i][stop_step[i]] - center
        angle = float(np.degrees(np.arctan2(offset[1], offset[0])))
        if start[i] > late:
            late_stops.append((round(float(start[i]), 1), round(clear[i] * metres, 1),
                               round(angle)))
        else:
            early_angles.append(angle)
    after = (start > late) & (stop_step < 0)
    closest = clear[after].min() * metres if after.any() else np.nan
    print(f"{folder.name:8s} late stops (start s, plan clearance mm, angle deg): {late_stops}; "
          f"closest plan after {late:.0f} s without a stop: {closest:.1f} mm")
    deviation = []
    if "tool_position" in log:
        times, tool = log["time"], log["tool_position"]
        duration = plans.shape[1] - 1
        step = float(scenario["planner"]["step_duration"])
        for i in np.flatnonzero((stop_step < 0) & (clear * metres < 60.0)):
            rows = (times >= start[i]) & (times <= start[i] + duration * step)
            if rows.any():
                center, radius = min(obstacles, key=lambda o: polyline_clearance(plans[i], *o))
                done = np.min(np.linalg.norm(tool[rows] - center, axis=1)) - radius
                deviation.append((done - polyline_clearance(plans[i], center, radius)) * metres)
    return early_angles, late_stops, deviation


def main() -> None:
    root = Path(sys.argv[1])
    late = float(sys.argv[2]) if len(sys.argv) > 2 else 100.0
    early, deviation = [], []
    for folder in sorted(root.glob("seed*"), key=lambda p: int(p.name[4:])):
        e, _, d = run_report(folder, late)
        early += e
        deviation += d
    counts, _ = np.histogram(early, bins=np.arange(-180, 181, 45))
    print("early stops per 45 deg sector from -180:", counts.tolist())
    if deviation:
        d = np.array(deviation)
        print(f"executed minus planned clearance, {d.size} near segments without a stop (mm): "
              f"min {d.min():.1f}, 5 % {np.percentile(d, 5):.1f}, median {np.median(d):.2f}")


if __name__ == "__main__":
    main()
