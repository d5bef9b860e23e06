"""``srnn-drake bench loop``: the E1 closed loop against the C++-only physics.

In one process and one go:

- **loop**: the full E1 closed loop (Drake backend, learning on, seed 0) for
  ``duration`` simulated seconds; its wall time is ``run_drake``'s own
  (``Simulator.Initialize`` + the segment-by-segment ``AdvanceTo`` loop, not
  the Diagram build).
- **baseline**: the same plant and scene (E1's obstacle included) + the same
  C++ InverseDynamicsController, driven by C++ ``TrajectorySource``\\ s
  following the tool path the first loop run recorded (its 100 Hz
  ``tool_position`` log, turned into joint positions with the station's IK
  and a C2 cubic).  No Python system; this is what the physics alone costs.

Loop and baseline runs alternate ``repeats`` times and the fastest of each
counts (other processes only ever add time; alternating keeps a load change
from landing on one side only).  ``loop_over_baseline`` is their ratio.
The same runs also report this process's CPU time (``loop_over_baseline_cpu``):
with other jobs on the machine, wall time includes waiting for a core and
CPU time does not, so it is the steadier estimate of the unloaded ratio.

With ``profile``, one more loop run under cProfile reports the top entries by
cumulative time.  cProfile inflates every Python call, so its shares overstate
the Python systems somewhat; the wall times above come from unprofiled runs.
"""

from __future__ import annotations

import copy
import cProfile
import os
import pstats
import time

import numpy as np

from srnn_drake.bench.core import add_verdict
from srnn_drake.bench.station import BuildBaselineDiagram, joint_path, time_baseline
from srnn_drake.scenario import Scenario, load_scenario
from srnn_drake.station.config import PlantConfig

#: The reference physics of ``loop_cpu_per_sim_s_over_reference``:
#: the earlier default plant configuration (1 ms, C++ inverse dynamics, point
#: contact), fixed here so the ratio keeps its meaning when defaults move.
REFERENCE_PLANT = PlantConfig(time_step=0.001, actuation="inverse_dynamics",
                              discrete_contact_approximation="lagged", contact_model="point",
                              use_sampled_output_ports=True)

#: Targets of the speed work (wall and CPU time; docs/speed.md).
TARGETS = {"loop_over_baseline": ("<=", 1.6), "realtime_factor": (">=", 15.0),
           "loop_over_baseline_cpu": ("<=", 1.4),
           "loop_cpu_per_sim_s_over_reference": ("<=", 0.7)}


def e1_scenario(duration: float, seed: int = 0, plant: PlantConfig | None = None) -> Scenario:
    """The packaged E1 scenario (learning on), ``duration`` simulated seconds;
    ``plant`` replaces ``station.plant`` (default: the scenario's own)."""
    scenario = load_scenario(scenario_name="e1")
    scenario.simulation_duration = float(duration)
    scenario.random_seed = seed
    if plant is not None:
        scenario.station.plant = copy.deepcopy(plant)
    scenario.visualization.figures = False
    scenario.validate()
    return scenario


def run_loop(scenario: Scenario):
    """One closed-loop run; returns (RunResult, wall seconds, CPU seconds).

    Both are ``run_drake``'s own measurements of the simulation
    (``Initialize`` + ``AdvanceTo``; summary ``wall_time_s``, ``cpu_time_s``).
    CPU seconds are this process's: on a loaded machine they estimate the
    unloaded wall time better than the wall time does.
    """
    from srnn_drake.backends.drake import run_drake

    result = run_drake(scenario)
    return result, float(result.summary["wall_time_s"]), float(result.summary["cpu_time_s"])


def build_baseline(scenario: Scenario, result,
                   plant: PlantConfig | None = None) -> tuple[object, dict]:
    """The C++-only Diagram following the tool path ``result`` recorded, with
    ``scenario``'s plant configuration or ``plant`` instead."""
    logs = result.extra_logs
    times = np.asarray(logs["time"], float)
    path = np.asarray(logs["tool_position"], float)
    times, first = np.unique(np.round(times, 9), return_index=True)
    path = path[first]
    config = copy.deepcopy(scenario.station)
    if plant is not None:
        config.plant = copy.deepcopy(plant)
    config.initial_position = list(map(float, path[0]))
    tic = time.perf_counter()
    knots = joint_path(config, path)
    ik_seconds = time.perf_counter() - tic
    diagram = BuildBaselineDiagram(config, times, knots, scenario.obstacles)
    return diagram, {"path_samples": int(len(times)), "path_ik_s": ik_seconds}


def _profile_loop(scenario: Scenario, top: int) -> tuple[list[dict], float]:
    profiler = cProfile.Profile()
    profiler.enable()
    run_loop(scenario)
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = max(stats.total_tt, 1e-12)
    rows = []
    for (filename, line, name), (_, ncalls, tottime, cumtime, _) in stats.stats.items():
        short = filename
        marker = f"{os.sep}srnn_drake{os.sep}"
        if marker in filename:
            short = "srnn_drake/" + filename.split(marker, 1)[1]
        label = name if filename == "~" else f"{short}:{line}({name})"
        rows.append({"function": label, "ncalls": int(ncalls),
                     "tottime_s": float(tottime), "cumtime_s": float(cumtime),
                     "cum_share": float(cumtime / total)})
    rows.sort(key=lambda r: -r["cumtime_s"])
    return rows[:top], float(stats.total_tt)


def bench_loop(duration: float = 60.0, *, repeats: int = 2, profile: bool = True,
               top: int = 25, seed: int = 0, plant: PlantConfig | None = None) -> dict:
    """Loop vs C++ baseline (the loop's own plant configuration) and vs the
    reference (the same baseline Diagram with ``REFERENCE_PLANT``); returns a
    JSON-ready dict.  ``plant`` replaces the scenario's ``station.plant`` for
    the loop and the baseline."""
    start = time.perf_counter()
    loop_walls, base_walls, loop_cpus, base_cpus, ref_cpus = [], [], [], [], []
    first, info, baseline, reference, sim = None, {}, None, None, float(duration)
    own = e1_scenario(duration, seed, plant).station.plant
    separate_reference = own != REFERENCE_PLANT
    for _ in range(repeats):
        result, wall, cpu = run_loop(e1_scenario(duration, seed, plant))
        loop_walls.append(wall)
        loop_cpus.append(cpu)
        if baseline is None:
            # Whole segments only: the loop simulates floor(duration / 0.8 s) of them.
            first, sim = result, float(result.summary["sim_time_s"])
            baseline, info = build_baseline(e1_scenario(duration, seed, plant), result)
            if separate_reference:
                reference, _ = build_baseline(e1_scenario(duration, seed), result,
                                              REFERENCE_PLANT)
        cpu0 = time.process_time()
        base_walls.append(time_baseline(baseline, sim))
        base_cpus.append(time.process_time() - cpu0)
        if reference is not None:
            ref_cpus.append(time_baseline(reference, sim, clock=time.process_time))
    loop_wall, base_wall = min(loop_walls), min(base_walls)
    loop_cpu, base_cpu = min(loop_cpus), min(base_cpus)
    # The loop at the reference configuration: the baseline *is* the reference.
    ref_cpu = min(ref_cpus) if ref_cpus else base_cpu
    out = {
        "sim_s": sim,
        "loop_wall_s": loop_wall, "baseline_wall_s": base_wall,
        "realtime_factor": sim / loop_wall,
        "baseline_realtime_factor": sim / base_wall,
        "loop_over_baseline": loop_wall / base_wall,
        "loop_cpu_s": loop_cpu, "baseline_cpu_s": base_cpu,
        "loop_over_baseline_cpu": loop_cpu / base_cpu,
        "reference_cpu_s": ref_cpu,
        "loop_cpu_per_sim_s": loop_cpu / sim,
        "reference_cpu_per_sim_s": ref_cpu / sim,
        "loop_cpu_per_sim_s_over_reference": loop_cpu / ref_cpu,
        "reference_is_baseline": not separate_reference,
        "plant": dict(own.__dict__),
        "loop_wall_runs_s": loop_walls, "baseline_wall_runs_s": base_walls,
        "loop_cpu_runs_s": loop_cpus, "baseline_cpu_runs_s": base_cpus,
        "reference_cpu_runs_s": ref_cpus or base_cpus,
        "repeats": repeats, "seed": seed,
        "loop_summary": {k: first.summary.get(k) for k in (
            "segments", "collisions", "via_points_reached", "laps", "max_penetration_mm")},
        **info,
    }
    if profile:
        entries, total = _profile_loop(e1_scenario(duration, seed, plant), top)
        out["profile"] = {"total_s": total, "top_cumulative": entries}
    return add_verdict(out, TARGETS, start)


def format_loop_table(result: dict) -> str:
    """Plain-text summary: wall times, ratios against targets, profile top entries."""
    lines = [
        f"E1 closed loop, {result['sim_s']:g} s simulated (fastest of {result['repeats']})",
        f"  loop      {result['loop_wall_s']:7.2f} s wall  realtime_factor "
        f"{result['realtime_factor']:6.2f}  (target {result['targets']['realtime_factor']})",
        f"  baseline  {result['baseline_wall_s']:7.2f} s wall  baseline_realtime_factor "
        f"{result['baseline_realtime_factor']:6.2f}",
        f"  loop_over_baseline {result['loop_over_baseline']:.3f}  "
        f"(target {result['targets']['loop_over_baseline']}); CPU time: loop "
        f"{result['loop_cpu_s']:.2f} s, baseline {result['baseline_cpu_s']:.2f} s, "
        f"ratio {result['loop_over_baseline_cpu']:.3f}",
        f"  loop CPU per simulated s {result['loop_cpu_per_sim_s']:.4f} s, "
        f"reference (1 ms plant, inverse dynamics, C++ sources) "
        f"{result['reference_cpu_per_sim_s']:.4f} s: loop_cpu_per_sim_s_over_reference "
        f"{result['loop_cpu_per_sim_s_over_reference']:.3f} (target "
        f"{TARGETS['loop_cpu_per_sim_s_over_reference'][0]} "
        f"{TARGETS['loop_cpu_per_sim_s_over_reference'][1]:g})",
        f"  load average {result['environment']['load_average_1min']:.2f} on "
        f"{result['environment']['cpus']} CPUs"]
    profile = result.get("profile")
    if profile:
        lines.append(f"profile (cProfile, {profile['total_s']:.2f} s), top by cumulative time:")
        for row in profile["top_cumulative"]:
            lines.append(f"  {row['cum_share']:6.1%} {row['cumtime_s']:7.3f} s "
                         f"{row['tottime_s']:7.3f} s self {row['ncalls']:>8}  "
                         f"{row['function']}")
    return "\n".join(lines)
