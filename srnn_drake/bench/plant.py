"""``srnn-drake bench plant``: the plant-configuration study (docs/speed.md).

For each named ``PlantConfig`` (``CONFIGS``), in one process:

- **physics CPU**: the C++-only baseline Diagram (``BuildBaselineDiagram``:
  plant, scene with E1's obstacle, joint control as the configuration says,
  C++ trajectory sources) on the tool path a reference E1 loop run recorded,
  timed against the *reference* (the earlier 1 ms default plant, ``REFERENCE_PLANT``)
  in the order reference, config, config, reference (ABBA); the ratio is
  the configuration's CPU time over the reference's, both for the same
  simulated time.
- **loop CPU**: the E1 closed loop (learning on, seed 0) with that plant,
  twice, between the two reference runs above: loop CPU per simulated second
  over the reference's (``run_loop``'s CPU time: the simulation's own,
  ``summary.cpu_time_s``).
- **E1 summary** of the first loop run: collisions, via points, learning
  segments, closest obstacle distance, deepest penetration.
- **tracking**: ``measure_tracking`` (free space, circle + figure-eight +
  wobbly path, every plan row): RMS and max error (bars 2 mm, 5 mm).
- **stop stress**: ``measure_stop_stress`` at the fastest plan speed
  (99.9th percentile of trained plans, 0.43 m/s) over 50 placements: stops
  latched and worst penetration (bar 3 mm; tests/station/test_safety_stress.py).

CPU time is this process's ``time.process_time``: on the shared 2-core
machine wall time includes waiting for a core.
"""

from __future__ import annotations

import copy
import time

import numpy as np

from srnn_drake.bench.core import add_verdict
from srnn_drake.bench.loop import REFERENCE_PLANT, build_baseline, e1_scenario, run_loop
from srnn_drake.bench.station import (PLAN_STEP_P999_TRAINED, STEP, measure_stop_stress,
                                      measure_tracking, time_baseline)
from srnn_drake.station.config import PlantConfig, StationConfig

#: The configurations of the study; "reference" is the earlier 1 ms default plant
#: (``REFERENCE_PLANT``, 1 ms); ``id_5ms`` is the default since.  5 ms
#: is the period of the tracker's reference and of the safety check (the
#: plant steps then fall on their event times).  ``id_5ms_sampled`` is the
#: default before the plant's outputs stopped being sampled (the step an
#: unrestricted update; see ``PlantConfig.use_sampled_output_ports``).
CONFIGS = {
    "reference": REFERENCE_PLANT,
    "id_2ms": PlantConfig(time_step=0.002),
    "id_4ms": PlantConfig(time_step=0.004),
    "id_5ms": PlantConfig(time_step=0.005),
    "id_5ms_sampled": PlantConfig(time_step=0.005, use_sampled_output_ports=True),
    "id_1ms_sap": PlantConfig(time_step=0.001, discrete_contact_approximation="sap"),
    "id_4ms_sap": PlantConfig(time_step=0.004, discrete_contact_approximation="sap"),
    "pd_1ms": PlantConfig(time_step=0.001, actuation="pd_in_plant"),
    "pd_2ms": PlantConfig(time_step=0.002, actuation="pd_in_plant"),
    "pd_4ms": PlantConfig(time_step=0.004, actuation="pd_in_plant"),
    "pd_5ms": PlantConfig(time_step=0.005, actuation="pd_in_plant"),
    "pd_1ms_sap": PlantConfig(time_step=0.001, actuation="pd_in_plant",
                              discrete_contact_approximation="sap"),
    "pd_4ms_sap": PlantConfig(time_step=0.004, actuation="pd_in_plant",
                              discrete_contact_approximation="sap"),
    "id_1ms_hydro_fallback": PlantConfig(time_step=0.001,
                                         contact_model="hydroelastic_with_fallback"),
}

#: Bars every configuration must meet to be a candidate default.
BARS = {"tracking_rms_mm": 2.0, "tracking_max_mm": 5.0, "stress_max_penetration_mm": 3.0}

#: The stress speed: the fastest plans (m/s).
STRESS_SPEED = PLAN_STEP_P999_TRAINED * StationConfig().workspace.half_size / STEP


def physics_cpu(diagram, duration: float) -> float:
    """CPU seconds (this process) of ``AdvanceTo(duration)`` (``time_baseline``'s rule)."""
    return time_baseline(diagram, duration, clock=time.process_time)


def _summary(result) -> dict:
    s = result.summary
    return {k: s.get(k) for k in ("segments", "collisions", "via_points_reached",
                                  "learning_segments", "min_obstacle_distance_mm",
                                  "max_penetration_mm", "laps")}


def measure_config(name: str, plant: PlantConfig, reference_run, duration: float,
                   placements: int, tracking_duration: float) -> dict:
    """All measurements of one configuration (see the module docstring)."""
    scenario = e1_scenario(duration)
    sim = float(reference_run.summary["sim_time_s"])
    ref_diagram, _ = build_baseline(scenario, reference_run, REFERENCE_PLANT)
    cfg_diagram, _ = build_baseline(scenario, reference_run, plant)
    ref, base, loops, summary = [], [], [], None
    physics_cpu(ref_diagram, 0.5)  # warm-up (first-run allocations), not counted
    physics_cpu(cfg_diagram, 0.5)
    ref.append(physics_cpu(ref_diagram, sim))
    base.append(physics_cpu(cfg_diagram, sim))
    for _ in range(2):
        result, _, cpu = run_loop(e1_scenario(duration, plant=plant))
        loops.append(cpu)
        summary = summary or _summary(result)
    base.append(physics_cpu(cfg_diagram, sim))
    ref.append(physics_cpu(ref_diagram, sim))
    ref_per_s = sum(ref) / (len(ref) * sim)
    row = {"name": name, "plant": dict(plant.__dict__), "sim_s": sim,
           "reference_cpu_runs_s": ref, "physics_cpu_runs_s": base, "loop_cpu_runs_s": loops,
           "reference_cpu_per_sim_s": ref_per_s,
           "physics_over_reference_cpu": sum(base) / sum(ref),
           "loop_cpu_per_sim_s": float(np.mean(loops)) / sim,
           "loop_cpu_per_sim_s_over_reference": float(np.mean(loops)) / sim / ref_per_s,
           "loop_over_own_physics_cpu": float(np.mean(loops)) / float(np.mean(base)),
           "e1": summary}
    config = StationConfig(plant=copy.deepcopy(plant))
    row.update(measure_tracking(tracking_duration, base=config))
    stress = measure_stop_stress(placements, (STRESS_SPEED,), base=config)
    s = stress["speeds"][f"{STRESS_SPEED:g}"]
    row.update({"stress_placements": placements, "stress_speed_m_s": STRESS_SPEED,
                "stress_stopped": s["stopped"],
                "stress_max_penetration_mm": s["penetration_mm"][2],
                "stress_min_signed_distance_mm": s["signed_distance_mm"][0],
                "stress_median_signed_distance_mm": s["signed_distance_mm"][1]})
    row["meets_bars"] = bool(all(row[k] <= v for k, v in BARS.items())
                             and row["stress_stopped"] == placements)
    return row


def bench_plant(names=None, *, duration: float = 60.0, placements: int = 50,
                tracking_duration: float = 8.0, progress=None) -> dict:
    """The study over ``names`` (default all of ``CONFIGS``); JSON-ready dict."""
    start = time.perf_counter()
    names = list(names or CONFIGS)
    unknown = [n for n in names if n not in CONFIGS]
    if unknown:
        raise ValueError(f"unknown plant configurations {unknown}; known: {list(CONFIGS)}")
    # The tool path every physics-only run follows: the reference loop's.
    reference_run, _, _ = run_loop(e1_scenario(duration, plant=REFERENCE_PLANT))
    rows = []
    for name in names:
        rows.append(measure_config(name, CONFIGS[name], reference_run, duration,
                                   placements, tracking_duration))
        if progress:
            progress(rows[-1])
    out = {"duration_s": duration, "placements": placements, "bars": BARS, "rows": rows}
    return add_verdict(out, {}, start)


COLUMNS = (("config", "name", 22, "s"), ("dt ms", "dt_ms", 5, ".0f"),
           ("physics/ref", "physics_over_reference_cpu", 11, ".3f"),
           ("loop/ref", "loop_cpu_per_sim_s_over_reference", 8, ".3f"),
           ("loop/own", "loop_over_own_physics_cpu", 8, ".3f"),
           ("rms mm", "tracking_rms_mm", 7, ".3f"), ("max mm", "tracking_max_mm", 7, ".3f"),
           ("stop", "stopped", 6, "s"), ("pen mm", "stress_max_penetration_mm", 7, ".3f"),
           ("min d mm", "stress_min_signed_distance_mm", 8, ".2f"),
           ("coll", "collisions", 4, "d"), ("via", "via", 4, "d"), ("learn", "learn", 5, "d"),
           ("bars", "bars_met", 4, "s"))


def format_plant_table(result: dict) -> str:
    """One line per configuration (CPU ratios, tracking, stress, E1 summary)."""
    from srnn_drake.bench.core import format_columns

    rows = []
    for r in result["rows"]:
        rows.append({**r, "dt_ms": r["plant"]["time_step"] * 1e3,
                     "stopped": f"{r['stress_stopped']}/{r['stress_placements']}",
                     "collisions": r["e1"]["collisions"], "via": r["e1"]["via_points_reached"],
                     "learn": r["e1"]["learning_segments"],
                     "bars_met": "yes" if r["meets_bars"] else "NO"})
    lines = format_columns(list(COLUMNS), rows)
    env = result["environment"]
    lines.append(f"{result['duration_s']:g} s E1 (seed 0) per loop run; stress "
                 f"{result['placements']} placements at {STRESS_SPEED:.3f} m/s; load average "
                 f"{env['load_average_1min']:.2f} on {env['cpus']} CPUs; "
                 f"{result['bench_wall_s']:.0f} s")
    return "\n".join(lines)
