"""``srnn-drake bench station``: accuracy, safety and speed of the Drake station.

Measured:
- ``tracking_rms_mm`` / ``tracking_max_mm``: tool vs plan at the plan's own
  time steps, free space, default plan speed (0.48 units/s = 0.144 m/s),
  on a circle and a figure-eight cut into 16-step plans.
- ``max_penetration_mm``: deepest tool penetration into an obstacle when
  plans drive the tool straight into it at 0.25 m/s, over random placements.
- ``realtime_factor``: simulated / wall time of the station tracking a
  looping reference for 60 s (no planner), with its loggers at 100 Hz.
- ``baseline_ratio``: that wall time over the wall time of the same plant +
  InverseDynamicsController driven by a C++ TrajectorySource of the same joint
  path, measured in the same run (alternating runs, fastest of each).
"""

from __future__ import annotations

import copy
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from srnn_drake.bench.core import add_verdict
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.plan import MentalPlan
from srnn_drake.station.station import (AddArmControl, AddLwr, AddScene, AddSimulationPlant,
                                        FilterWristCollisions, MakeControlPlant, MakeIk,
                                        StationConfig)
from srnn_drake.station.harness import BuildPlanDiagram, ReadLogs
from srnn_drake.station.ik import TRACKING_TOLERANCES
from srnn_drake.systems.plan_source import loop_path, plans_along

#: Targets the station was built to meet.
TARGETS = {"tracking_rms_mm": ("<=", 2.0), "tracking_max_mm": ("<=", 5.0),
           "max_penetration_mm": ("<=", 2.0), "realtime_factor": (">=", 12.0),
           "baseline_ratio": ("<=", 2.0)}

STEP = 0.05  # plan step (s)
SPEED = 0.48  # default plan speed (normalized units / s): ~0.024 per 50 ms step


def figure_eight(duration: float, amplitude: float = 0.6) -> np.ndarray:
    """u = A sin(w t), v = A sin(2 w t) / 2, w chosen for mean speed SPEED."""
    s = np.linspace(0, 2 * np.pi, 2001)
    d = np.hypot(amplitude * np.cos(s), amplitude * np.cos(2 * s))
    omega = SPEED / np.mean(d)
    t = np.arange(int(round(duration / STEP)) + 1) * STEP
    return np.column_stack([amplitude * np.sin(omega * t),
                            0.5 * amplitude * np.sin(2 * omega * t)])


def wobbly_path(duration: float, seed: int = 0) -> np.ndarray:
    """A random smooth path like a decoded SRNN plan: a random walk of
    0.024-unit steps whose heading drifts, Gaussian-smoothed over 2 steps,
    kept inside [-0.9, 0.9]^2 by reflecting the heading."""
    rng = np.random.default_rng(seed)
    n = int(round(duration / STEP)) + 1
    p, heading, pts = np.zeros(2), 0.0, []
    for _ in range(n + 8):
        heading += rng.normal(0.0, 0.35)
        step = SPEED * STEP * np.array([np.cos(heading), np.sin(heading)])
        for axis in range(2):
            if abs(p[axis] + step[axis]) > 0.9:
                step[axis] = -step[axis]
                heading = np.arctan2(step[1], step[0])
        p = p + step
        pts.append(p.copy())
    pts = np.array(pts)
    kernel = np.exp(-0.5 * (np.arange(-6, 7) / 2.0) ** 2)
    kernel /= kernel.sum()
    smooth = np.column_stack([np.convolve(pts[:, i], kernel, mode="valid")
                              for i in range(2)])
    return smooth[:n]


def _config(base: StationConfig | None, start) -> StationConfig:
    config = copy.deepcopy(base) if base is not None else StationConfig()
    config.initial_position = [float(start[0]), float(start[1])]
    return config


def _simulate(config: StationConfig, obstacles, plans, duration: float,
              log_period: float):
    run = BuildPlanDiagram(config, obstacles, plans, log_period=log_period)
    simulator = Simulator(run.diagram)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    return ReadLogs(run.loggers, simulator.get_context()), wall


def _plan_errors(config: StationConfig, path: np.ndarray, logs: dict,
                 duration: float) -> np.ndarray:
    """|tool - plan| (m) at every plan row k >= 1 with time <= duration."""
    t, tool = logs["time"], logs["tool_position"]
    k = np.arange(1, int(round(duration / STEP)) + 1)
    idx = np.searchsorted(t, k * STEP - 1e-9)
    ok = (idx < len(t)) & (np.abs(t[np.minimum(idx, len(t) - 1)] - k * STEP) < 1e-6)
    return np.linalg.norm(tool[idx[ok]] - path[k[ok]], axis=1) * config.workspace.half_size


def measure_tracking(duration: float = 8.0, base: StationConfig | None = None) -> dict:
    """Free-space tracking error on a circle, a figure-eight and a wobbly path."""
    errors = []
    for path in (loop_path(duration + 1.0, speed=SPEED), figure_eight(duration + 1.0),
                 wobbly_path(duration + 1.0)):
        config = _config(base, path[0])
        logs, _ = _simulate(config, [], plans_along(path, step_duration=STEP), duration,
                            log_period=0.001)
        assert logs["stop"].max() == 0.0, "free-space run stopped"
        errors.append(_plan_errors(config, path, logs, duration))
    e = np.concatenate(errors) * 1e3
    return {"tracking_rms_mm": float(np.sqrt(np.mean(e ** 2))),
            "tracking_max_mm": float(e.max()), "tracking_samples": int(e.size)}


def measure_penetration(trials: int = 20, speed: float = 0.25, seed: int = 0,
                        base: StationConfig | None = None) -> dict:
    """Drives the tool into a random obstacle at ``speed`` (m/s), ``trials`` times."""
    rng = np.random.default_rng(seed)
    ws = (base or StationConfig()).workspace
    units_per_s = speed / ws.half_size
    depths, clearances, stopped = [], [], 0
    while len(depths) < trials:
        center = rng.uniform(-0.45, 0.45, 2)
        radius = rng.uniform(0.1, 0.25)
        angle = rng.uniform(0, 2 * np.pi)
        direction = np.array([np.cos(angle), np.sin(angle)])
        # A random run-up, so the contact falls at a random phase of the
        # safety check and of the reference sampling.
        run_up = rng.uniform(0.2, 0.3)
        start = center - direction * (radius + run_up)
        if np.abs(start).max() > 0.95:
            continue
        n = int(np.ceil((radius + run_up) / (units_per_s * STEP))) + 4
        rows = start + np.outer(np.arange(n + 1) * STEP * units_per_s, direction)
        config = _config(base, start)
        obstacle = Obstacle(center=list(center), radius=float(radius))
        plan = MentalPlan(rows, start_time=0.05, step_duration=STEP)
        logs, _ = _simulate(config, [obstacle], [plan], plan.end_time + 0.3,
                            log_period=0.001)
        gap = ((np.linalg.norm(logs["tool_position"] - center, axis=1) - radius)
               * ws.half_size - config.tool_radius)
        depths.append(max(0.0, -gap.min()) * 1e3)
        clearances.append(gap.min() * 1e3)
        stopped += int(logs["stop"].max() > 0.5)
    return {"max_penetration_mm": float(max(depths)), "penetration_trials": trials,
            "penetration_speed_m_s": speed, "stopped_trials": stopped,
            "min_clearance_mm": float(min(clearances)),
            "mean_clearance_mm": float(np.mean(clearances))}


#: Plan speeds measured from sampled SRNN plans (normalized units per 50 ms
#: step; tests/test_safety_stress.py): 99.9th percentile of the step length
#: over 20 000 plans of the untrained e1 network from random starts (0.0476),
#: and over 3 000 plans of a network trained on e1 (seed 0) from random
#: starts outside the obstacles (0.0719, the largest of the two).
PLAN_STEP_P999_UNTRAINED = 0.0476
PLAN_STEP_P999_TRAINED = 0.0719


def scene_signed_distance(query, obstacle_ids: frozenset) -> float:
    """Smallest signed distance (m) between any robot geometry and an obstacle.

    Uncapped below (penetration is negative); pairs farther than 5 cm are
    reported as 0.05.
    """
    best = 0.05
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.05):
        if (pair.id_A in obstacle_ids) != (pair.id_B in obstacle_ids):
            best = min(best, pair.distance)
    return best


def approach_obstacle(center, radius: float, direction, speed: float, run_up: float,
                      base: StationConfig | None = None, settle: float = 0.2) -> dict:
    """Drives the tool in a straight line at ``speed`` (m/s) into one obstacle.

    The plan starts ``run_up`` (normalized) short of the surface and runs
    through the obstacle's centre; the simulation ends ``settle`` s after the
    nominal contact.  The signed distance from SceneGraph is checked after
    every simulator step (at least every plant step, where the state
    changes), so the minimum is the true deepest point of the approach.
    """
    center, direction = np.asarray(center, float), np.asarray(direction, float)
    ws = (base or StationConfig()).workspace
    units_per_step = speed / ws.half_size * STEP
    start = center - direction * (radius + run_up)
    n = int(np.ceil((radius + run_up) / units_per_step))
    rows = start + np.outer(np.arange(n + 1) * units_per_step, direction)
    config = _config(base, start)
    plan = MentalPlan(rows, start_time=0.05, step_duration=STEP)
    run = BuildPlanDiagram(config, [Obstacle(center=list(center), radius=float(radius))],
                           [plan], log_period=0.005)
    simulator = Simulator(run.diagram)
    context = simulator.get_mutable_context()
    query_port = run.station.GetOutputPort("query_object")
    station_context = run.station.GetMyContextFromRoot(context)
    seen = {"min": np.inf, "time": np.nan, "steps": 0}

    def monitor(root_context):
        query = query_port.Eval(station_context)
        ids = seen.get("ids")
        if ids is None:
            inspector = query.inspector()
            ids = seen["ids"] = frozenset(
                i for i in inspector.GetAllGeometryIds()
                if inspector.GetName(i).startswith("obstacle_"))
        distance = scene_signed_distance(query, ids)
        if distance < seen["min"]:
            seen["min"], seen["time"] = distance, root_context.get_time()
        seen["steps"] += 1
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    contact_time = plan.start_time + run_up / (speed / ws.half_size)
    simulator.AdvanceTo(contact_time + settle)
    logs = ReadLogs(run.loggers, context)
    stop = run.station.GetOutputPort("stop_time").Eval(station_context)[0]
    tool_gap = ((np.linalg.norm(logs["tool_position"] - center, axis=1) - radius)
                * ws.half_size - config.tool_radius)
    # Tool speed reached before the stop (m/s), from the 5 ms log.
    moving = logs["time"][1:] <= (stop if np.isfinite(stop) else np.inf)
    speeds = (np.linalg.norm(np.diff(logs["tool_position"], axis=0), axis=1)
              / np.diff(logs["time"]) * ws.half_size)
    return {"center": center.tolist(), "radius": float(radius),
            "tool_speed_m_s": float(speeds[moving].max()) if moving.any() else 0.0,
            "direction": direction.tolist(), "speed_m_s": float(speed),
            "run_up": float(run_up), "stopped": bool(logs["stop"].max() > 0.5),
            "stop_time": float(stop), "contact_time": float(contact_time),
            "min_signed_distance_mm": float(seen["min"] * 1e3),
            "min_time": float(seen["time"]), "end_time": float(contact_time + settle),
            "min_tool_gap_mm": float(tool_gap.min() * 1e3), "checks": seen["steps"],
            "penetration_mm": float(max(0.0, -seen["min"]) * 1e3)}


def random_placements(count: int, seed: int = 0) -> list[tuple]:
    """``count`` random (centre, radius, direction, run_up) inside the square.

    Centre in [-0.6, 0.6]^2, radius in [0.08, 0.3] (normalized), approach
    direction uniform; the run-up (0.15-0.25 units from the surface) puts the
    contact at a random phase of the 5 ms safety check; starts outside
    [-0.95, 0.95]^2 are redrawn.
    """
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        center = rng.uniform(-0.6, 0.6, 2)
        radius = float(rng.uniform(0.08, 0.3))
        angle = rng.uniform(0, 2 * np.pi)
        direction = np.array([np.cos(angle), np.sin(angle)])
        run_up = float(rng.uniform(0.15, 0.25))
        if np.abs(center - direction * (radius + run_up)).max() <= 0.95:
            out.append((center, radius, direction, run_up))
    return out


def measure_stop_stress(placements: int = 50, speeds=(0.25,), seed: int = 0,
                        base: StationConfig | None = None) -> dict:
    """``approach_obstacle`` over random placements at each speed (m/s).

    Returns per-speed rows and min/median/max of the penetration and of the
    closest signed distance.
    """
    result = {"placements": placements, "seed": seed, "speeds": {}}
    for speed in speeds:
        rows = [approach_obstacle(c, r, d, speed, u, base)
                for c, r, d, u in random_placements(placements, seed)]
        d = np.array([row["min_signed_distance_mm"] for row in rows])
        p = np.array([row["penetration_mm"] for row in rows])
        v = np.array([row["tool_speed_m_s"] for row in rows])
        result["speeds"][f"{speed:g}"] = {
            "tool_speed_m_s": [float(v.min()), float(np.median(v)), float(v.max())],
            "rows": rows, "stopped": int(sum(row["stopped"] for row in rows)),
            "penetration_mm": [float(p.min()), float(np.median(p)), float(p.max())],
            "signed_distance_mm": [float(d.min()), float(np.median(d)), float(d.max())]}
    return result


def format_stress_table(result: dict) -> str:
    """Per speed: stops latched and min / median / max of penetration and distance."""
    head = (f"{'speed m/s':>9}  {'stopped':>7}  {'penetration mm min/med/max':>27}  "
            f"{'signed distance mm min/med/max':>31}  {'tool m/s min/max':>16}")
    title = (f"{result['placements']} placements (seed {result['seed']}); signed "
             "distance robot-obstacle checked at every simulator step")
    lines = [title, head]
    for speed, s in result["speeds"].items():
        p, d = s["penetration_mm"], s["signed_distance_mm"]
        lines.append(f"{speed:>9}  {s['stopped']:>3}/{len(s['rows']):<3}  "
                     f"{p[0]:>8.3f} {p[1]:>8.3f} {p[2]:>8.3f}  "
                     f"{d[0]:>9.3f} {d[1]:>9.3f} {d[2]:>9.3f}  "
                     f"{s['tool_speed_m_s'][0]:>7.3f} {s['tool_speed_m_s'][2]:>7.3f}")
    return "\n".join(lines)


def joint_path(config: StationConfig, path: np.ndarray) -> np.ndarray:
    """IK of every row of ``path`` (normalized tool positions), seeded by the
    previous row; (len(path), 7) joint positions."""
    ik = MakeIk(config)
    ws = config.workspace
    q = ik.solve(ws.to_world(path[0]), ik.q_nominal, max_iterations=300).q
    knots = []
    for p in path:
        q = ik.solve(ws.to_world(p), q, **TRACKING_TOLERANCES).q
        knots.append(q)
    return np.array(knots)


def BuildBaselineDiagram(config: StationConfig, times: np.ndarray, knots: np.ndarray,
                         obstacles=()):
    """The C++-only reference: the station's plant and scene (with ``obstacles``)
    + its joint control (``AddArmControl``: the inverse-dynamics controller, or
    PD in the plant + feed-forward, as ``config.plant`` says), driven by C++
    TrajectorySources of a C2 cubic through the joint ``knots`` (rows) at
    ``times``.  No Python system."""
    traj = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        np.asarray(times, float), np.asarray(knots, float).T, np.zeros(7), np.zeros(7))
    control_plant = MakeControlPlant(config)
    builder = DiagramBuilder()
    plant, scene_graph = AddSimulationPlant(builder, config)
    arm = AddLwr(plant, config)
    AddScene(plant, config, list(obstacles))
    plant.Finalize()
    FilterWristCollisions(plant, scene_graph, arm,
                          whole_arm=not config.scene.arm_self_collision)
    plant.SetDefaultPositions(arm, knots[0])
    state_source = builder.AddSystem(TrajectorySource(traj, output_derivative_order=1))
    accel_source = builder.AddSystem(TrajectorySource(traj.derivative(2)))
    AddArmControl(builder, plant, arm, control_plant, config, state_source.get_output_port(),
                  accel_source.get_output_port(), knots[0])
    return builder.Build()


def time_baseline(diagram, duration: float, clock=time.perf_counter) -> float:
    """Seconds of ``AdvanceTo(duration)`` on a fresh, initialized Simulator (the build
    and ``Initialize`` not counted): wall time, or CPU time with
    ``clock=time.process_time``."""
    simulator = Simulator(diagram)
    simulator.Initialize()
    start = clock()
    simulator.AdvanceTo(duration)
    return clock() - start


def _baseline_wall(config: StationConfig, path: np.ndarray, duration: float) -> float:
    """Plant + C++ InverseDynamicsController + C++ TrajectorySource of the same path."""
    knots = joint_path(config, path)
    diagram = BuildBaselineDiagram(config, np.arange(len(path)) * STEP, knots)
    return time_baseline(diagram, duration)


def measure_speed(duration: float = 60.0, repeats: int = 2,
                  base: StationConfig | None = None) -> dict:
    """Station vs C++ baseline wall time on the same ``duration`` s looping reference.

    Baseline and station runs alternate ``repeats`` times and the fastest of
    each counts: other processes on the machine only ever add time, and
    alternating keeps a load change from landing on one side only.
    """
    path = loop_path(duration + 1.0, speed=SPEED)
    config = _config(base, path[0])
    plans = plans_along(path, step_duration=STEP)
    baseline, station = [], []
    for _ in range(repeats):
        baseline.append(_baseline_wall(config, path, duration))
        station.append(_simulate(config, [], plans, duration, log_period=0.01)[1])
    b, s = min(baseline), min(station)
    return {"realtime_factor": duration / s, "baseline_ratio": s / b,
            "station_wall_s": s, "baseline_wall_s": b,
            "station_wall_runs_s": station, "baseline_wall_runs_s": baseline,
            "baseline_realtime_factor": duration / b, "speed_sim_s": duration}


def bench_station(*, tracking_duration: float = 8.0, penetration_trials: int = 20,
                  speed_duration: float = 60.0, config: StationConfig | None = None) -> dict:
    """Runs all station measurements; returns a JSON-ready dict.

    ``config`` (default StationConfig()) is the station measured; its
    initial_position is set per run.
    """
    start = time.perf_counter()
    result = {}
    result.update(measure_tracking(tracking_duration, base=config))
    result.update(measure_penetration(penetration_trials, base=config))
    result.update(measure_speed(speed_duration, base=config))
    return add_verdict(result, TARGETS, start)


def format_station_table(result: dict) -> str:
    """A plain-text table of the measured values against their targets."""
    rows = [("metric", "measured", "target", "met")]
    for key, (op, value) in TARGETS.items():
        rows.append((key, f"{result[key]:.3f}", f"{op} {value:g}",
                     "yes" if result["met"][key] else "NO"))
    width = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, width)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in width))
    env = result.get("environment", {})
    lines.append("")
    lines.append(
        f"tracking: {result['tracking_samples']} plan rows (circle, figure-eight, wobbly; "
        f"{SPEED} units/s); penetration: {result['stopped_trials']}/"
        f"{result['penetration_trials']} stopped at {result['penetration_speed_m_s']} m/s, "
        f"min clearance {result['min_clearance_mm']:.2f} mm; speed: station "
        f"{result['station_wall_s']:.2f} s, baseline {result['baseline_wall_s']:.2f} s "
        f"wall (fastest of {len(result['station_wall_runs_s'])} alternating runs) for "
        f"{result['speed_sim_s']:g} s simulated (baseline "
        f"{result['baseline_realtime_factor']:.1f}x real time); load average "
        f"{env.get('load_average_1min', float('nan')):.2f} on {env.get('cpus')} CPUs")
    return "\n".join(lines)
