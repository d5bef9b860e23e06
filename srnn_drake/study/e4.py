"""``srnn-drake experiment e4``: joint faults over seeds, judged against issue 24's bars.

Conditions (packaged scenarios, docs/faults.md): ``e4_limit`` (the elbow loses
range at 100 s), ``e4_limit_from_start`` (the same fault from t = 0: the best the
network could do), ``e4_lock`` and ``e4_lock_from_start`` (the wrist locks),
``e4_repair`` (the limit repaired at 250 s, with a via point in the freed
region), each of them with ``_where`` (``station.tracking_stop.hold: where``:
a tracking stop holds where the arm is, not at its last well-tracked pose), and ``astar``
(the A* baseline on ``e4_limit``, marking the cells where tracking failed as it
marks contacts); ``e4_limit_ik_measured`` and ``e4_lock_ik_measured`` (the
tracker's IK seeded from the measured joints); ``_no_reopen`` (what tracking stops
taught is kept: ``learner.tracking_reopen: false``, the default before this was
measured), ``_reopen`` (undone while the task stalls since the last reached via
point, ``tracking_reopen_clock: reach``) and ``_reopen_quiet`` (the default spelt
out: the stall counted from the last tracking stop too).  Each run is compared with the offline
ground truth (``station/reachability.py``): the share of the learned inhibition
inside the unreachable set.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np

from srnn_drake.core.files import atomic_write_text
from srnn_drake.study.engine import RunSpec, run_specs
from srnn_drake.study.tables import count, median, median_iqr

#: condition -> (scenario, overrides)
CONDITIONS = {
    "e4_limit": ("e4_limit", ()),
    "e4_limit_from_start": ("e4_limit_from_start", ()),
    "e4_lock": ("e4_lock", ()),
    "e4_lock_from_start": ("e4_lock_from_start", ()),
    "e4_repair": ("e4_repair", ()),
    "astar": ("e4_limit", ("{method: astar}",)),
}
# Every fault condition with a tracking stop that holds where the arm is when it
# latches (the default before the last-good hold).
CONDITIONS.update({f"{name}_where": (scenario, ("{station: {tracking_stop: {hold: where}}}",))
                   for name, (scenario, extra) in list(CONDITIONS.items()) if not extra})
# The tracker's IK seeded from the measured joints (station.tracker.ik_seed).
CONDITIONS.update({f"{name}_ik_measured": (name, ("{station: {tracker: {ik_seed: measured}}}",))
                   for name in ("e4_limit", "e4_lock")})
# What tracking stops taught is undone while the task stalls (learner.tracking_reopen,
# on by default): the stall counted from the last reached via point only (the first
# form), from the last tracking stop too (the default, spelt out), and not at all.
CONDITIONS.update({f"{name}_reopen": (name, (
    "{learner: {tracking_reopen: true, tracking_reopen_clock: reach}}",))
    for name in ("e4_limit", "e4_limit_from_start", "e4_repair")})
CONDITIONS.update({f"{name}_reopen_quiet": (name, (
    "{learner: {tracking_reopen: true, tracking_reopen_clock: tracking_stop}}",))
    for name in ("e4_limit", "e4_limit_from_start", "e4_repair", "e4_lock")})
CONDITIONS.update({f"{name}_no_reopen": (name, ("{learner: {tracking_reopen: false}}",))
                   for name in ("e4_limit", "e4_limit_from_start", "e4_repair", "e4_lock")})
#: Issue 24's bars.
RECOVERY_S, DISSONANT_SEGMENTS, THROUGHPUT_RATIO = 10.0, 5, 0.8
REPAIR_REACH_S, REPAIR_SEEDS, INHIBITED_INSIDE = 30.0, 0.9, 0.7
#: The via point in the region the repair frees (e4_repair's loop after 250 s).
FREED_VIA = (0.0, -0.7)
#: Grid of the offline maps.
MAP_POINTS = 31

KEYS = ("fault_recovery_s", "dissonant_segments_after_fault", "tracking_stops",
        "collisions", "throughput_before_repair_per_min", "throughput_per_min",
        "max_penetration_mm", "inhibited_inside_share", "inhibited_inside_share_after_fault",
        "repair_reach_s")


@functools.lru_cache(maxsize=8)
def _map(joint: str, kind: str, lower: float | None, upper: float | None,
         lock_value: float | None):
    from srnn_drake.core.timeline import JointFault
    from srnn_drake.station.reachability import fault_map
    from srnn_drake.station.station import StationConfig

    return fault_map(StationConfig(), JointFault(joint, kind, lower, upper), lock_value,
                     n=MAP_POINTS)


def measure_e4(spec: RunSpec, result) -> dict:
    """The summary, the reach times, and the learned map against the ground truth."""
    from srnn_drake.station.reachability import inhibited_inside

    scenario = result.scenario
    step = scenario.planner.step_duration
    summary = dict(result.summary)
    reached = [(r.start_time + row * step, r.active_via, r.executed[row].tolist())
               for r in result.records for row in r.reached_rows]
    timeline = scenario.timeline()
    fault = timeline.first_fault_time()
    out = {"summary": summary, "reached": reached,
           "dissonant_times": [r.start_time for r in result.records if np.any(r.alpha > 0)],
           "tracking_stop_times": [], "inhibited_inside_share": None, "repair_reach_s": None}
    if fault is None:
        return out
    first = next(f for f in timeline.faults_at(fault).values())
    lock = None
    if first.kind == "lock":
        lock = next(e["position"] for e in summary.get("joint_faults", [])
                    if e["joint"] == first.joint and e["kind"] == "lock")
    fault_map = _map(first.joint, first.kind, first.lower, first.upper, lock)
    out["unreachable_share"] = float(1 - fault_map.reachable.mean())
    out["untracked_share"] = float(1 - fault_map.tracked.mean())
    if result.incoming_change is not None:
        positions = result.srnn.grid.positions
        # The map after the fault is what the run ends with (before any repair:
        # e4_repair's learned map at 250 s, the last phase change before it).
        change = result.incoming_change
        phases = result.extra_logs.get("phase_weight_change")
        repair = timeline.repair_time()
        if repair is not None and phases is not None:
            index = [p.start for p in timeline.phases[1:]].index(repair)
            change = phases[index]
        share = inhibited_inside(change, positions, ~fault_map.reachable_at(positions))
        out.update(share)
        tracked = inhibited_inside(change, positions, ~fault_map.tracked_at(positions))
        out["inhibited_inside_untracked_share"] = tracked["inhibited_inside_share"]
        out["incoming_change"] = np.asarray(change).tolist()
    repair = timeline.repair_time()
    if repair is not None:
        times = [t for t, _, p in reached
                 if t >= repair and np.hypot(p[0] - FREED_VIA[0], p[1] - FREED_VIA[1]) < 0.15]
        out["repair_reach_s"] = times[0] - repair if times else None
    return out


def after_fault_share(folder: Path, row: dict) -> float | None:
    """The share of the inhibition learned *after* the fault (and before any repair) that
    lies in the unreachable set, from the run folder's log: the final mean incoming change
    (or the one at the repair) minus the one at the fault.  None for a fault from t = 0
    (nothing was learned before it; ``inhibited_inside_share`` is the whole map then)."""
    from srnn_drake.core.grid import StateGrid
    from srnn_drake.scenario import load_scenario
    from srnn_drake.station.reachability import inhibited_inside

    log = folder / "log.npz"
    if not log.exists():
        return None
    scenario = load_scenario(filename=str(folder / "scenario.yaml"))
    timeline = scenario.timeline()
    fault, repair = timeline.first_fault_time(), timeline.repair_time()
    data = np.load(log)
    if fault is None or fault <= 0 or "phase_weight_change" not in data:
        return None
    maps = data["phase_weight_change"]  # before each change, then the final map
    starts = [p.start for p in timeline.phases[1:]]
    after = maps[starts.index(repair)] if repair is not None else maps[-1]
    change = after - maps[starts.index(fault)]
    first = next(iter(timeline.faults_at(fault).values()))
    lock = None
    if first.kind == "lock":
        lock = next((e["position"] for e in row["summary"].get("joint_faults", [])
                     if e["joint"] == first.joint and e["kind"] == "lock"), None)
    fault_map = _map(first.joint, first.kind, first.lower, first.upper, lock)
    positions = StateGrid(scenario.network.grid_size).positions
    return inhibited_inside(change, positions,
                            ~fault_map.reachable_at(positions))["inhibited_inside_share"]


def experiment_e4(out: Path, seeds: list[int], backend: str, workers: int,
                  duration: float | None = None,
                  conditions: list[str] | None = None) -> dict:
    """Every condition per seed on Drake; ``e4.md``, ``e4.json`` and the figures in ``out``."""
    if backend != "drake":
        from srnn_drake.core.errors import UsageError

        raise UsageError(f"--backend: experiment e4 needs the drake backend (joint faults), "
                         f"got {backend}")
    conditions = list(conditions or CONDITIONS)
    specs = []
    for condition in conditions:
        scenario, overrides = CONDITIONS[condition]
        specs += [RunSpec(scenario=scenario, overrides=overrides, backend="drake", seed=s,
                          duration=duration, out=str(out / f"{condition}-seed{s}"),
                          label=condition, tags={"condition": condition})
                  for s in seeds]
    outcomes = run_specs(specs, measure_e4, execution="process" if workers > 1 else "serial",
                         workers=workers, desc="experiment e4", resume=True)
    rows = {}
    for spec, outcome in zip(specs, outcomes):
        key = (spec.tags["condition"], spec.seed)
        if outcome.status == "ok":
            row = outcome.row
            atomic_write_text(_measure_file(spec), json.dumps(row))
        elif outcome.status == "skipped" and _measure_file(spec).exists():
            row = json.loads(_measure_file(spec).read_text())
        else:
            why = outcome.error or f"run folder complete, {_measure_file(spec)} missing"
            raise RuntimeError(f"{spec.label} seed {spec.seed}: {why}")
        row["inhibited_inside_share_after_fault"] = after_fault_share(Path(spec.out), row)
        rows[key] = row
    verdicts = _verdicts(rows, conditions, seeds)
    _write(out, rows, verdicts, conditions, seeds)
    _figures(out, rows, conditions, seeds)
    return verdicts


def _measure_file(spec: RunSpec) -> Path:
    """Where a run's e4 measurements are kept, beside its run folder."""
    return Path(spec.out + ".e4.json")


def _value(row: dict, key: str):
    if key in row and key != "summary":
        return row[key]
    return row["summary"].get(key)


def _verdicts(rows: dict, conditions: list[str], seeds: list[int]) -> dict:
    def values(condition, key):
        return [_value(rows[(condition, s)], key) for s in seeds if (condition, s) in rows]

    verdicts = {}
    for fault in ("limit", "lock"):
        name, base = f"e4_{fault}", f"e4_{fault}_from_start"
        if name not in conditions:
            continue
        recovery = median(values(name, "fault_recovery_s"))
        dissonant = median(values(name, "dissonant_segments_after_fault"))
        throughput = median(values(name, "throughput_before_repair_per_min"))
        reference = median(values(base, "throughput_before_repair_per_min")) \
            if base in conditions else None
        inside = median(values(name, "inhibited_inside_share"))
        penetration = max((v or 0.0) for v in values(name, "max_penetration_mm"))
        verdicts[name] = {
            "fault_recovery_s": recovery, "recovery_pass": recovery is not None
            and recovery <= RECOVERY_S,
            "dissonant_segments_after_fault": dissonant,
            "dissonant_pass": dissonant is not None and dissonant <= DISSONANT_SEGMENTS,
            "throughput_last_100s": throughput, "from_start_throughput_last_100s": reference,
            "throughput_ratio": (throughput / reference if reference else None),
            "throughput_pass": bool(reference and throughput is not None
                                    and throughput >= THROUGHPUT_RATIO * reference),
            "inhibited_inside_share": inside,
            "inhibited_inside_pass": inside is not None and inside >= INHIBITED_INSIDE,
            "max_penetration_mm": penetration,
        }
    if "e4_repair" in conditions:
        reach = values("e4_repair", "repair_reach_s")
        within = [r is not None and r <= REPAIR_REACH_S for r in reach]
        verdicts["e4_repair"] = {"repair_reach_s": reach, "reached_within_30s": count(within),
                                 "pass": sum(within) >= REPAIR_SEEDS * len(within)}
    return verdicts


def _write(out: Path, rows: dict, verdicts: dict, conditions: list[str],
           seeds: list[int]) -> None:
    lines = ["# E4: joint faults (issue 24)", "",
             "Medians [IQR] over seeds " + ", ".join(map(str, seeds)) + ".", "",
             "| condition | runs | " + " | ".join(KEYS) + " |",
             "|---|---|" + "---|" * len(KEYS)]
    for condition in conditions:
        got = [rows[(condition, s)] for s in seeds if (condition, s) in rows]
        cells = [median_iqr([_value(r, k) for r in got], 2) for k in KEYS]
        lines.append(f"| {condition} | {len(got)} | " + " | ".join(cells) + " |")
    lines += ["", "Per run:", "", "| condition | seed | " + " | ".join(KEYS) + " |",
              "|---|---|" + "---|" * len(KEYS)]
    for condition in conditions:
        for s in seeds:
            if (condition, s) not in rows:
                continue
            row = rows[(condition, s)]
            cells = []
            for k in KEYS:
                v = _value(row, k)
                cells.append("–" if v is None else f"{v:.3g}" if isinstance(v, float) else str(v))
            lines.append(f"| {condition} | {s} | " + " | ".join(cells) + " |")
    lines += ["", "Bars:", "", "```json", json.dumps(verdicts, indent=2), "```"]
    atomic_write_text(out / "e4.md", "\n".join(lines) + "\n")
    atomic_write_text(out / "e4.json", json.dumps(
        {"verdicts": verdicts, "rows": {f"{c}-seed{s}": {k: _value(r, k) for k in KEYS}
                                        for (c, s), r in rows.items()}}, indent=2))


def _figures(out: Path, rows: dict, conditions: list[str], seeds: list[int]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    edges = np.arange(0.0, 400.0 + 20.0, 20.0)
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for condition in conditions:
        got = [rows[(condition, s)] for s in seeds if (condition, s) in rows]
        if not got:
            continue
        reach = np.median([np.histogram([t for t, _, _ in r["reached"]], edges)[0] * 3
                           for r in got], axis=0)
        dissonant = np.median([np.histogram(r["dissonant_times"], edges)[0] for r in got],
                              axis=0)
        axes[0].step(edges[:-1], reach, where="post", label=condition)
        axes[1].step(edges[:-1], dissonant, where="post", label=condition)
    axes[0].set_ylabel("via points / min (20 s bins)")
    axes[1].set_ylabel("dissonant segments / 20 s")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.axvline(100.0, color="k", lw=0.8, ls="--")
    axes[0].legend(fontsize=7)
    fig.suptitle("E4: throughput and dissonance over time (median over seeds)")
    fig.tight_layout()
    fig.savefig(out / "e4_time.png", dpi=100)
    plt.close(fig)
    maps = [c for c in ("e4_limit", "e4_lock", "e4_repair") if (c, seeds[0]) in rows
            and "incoming_change" in rows[(c, seeds[0])]]
    if not maps:
        return
    fig, axes = plt.subplots(1, len(maps), figsize=(4.5 * len(maps), 4.2), squeeze=False)
    for ax, condition in zip(axes[0], maps):
        row = rows[(condition, seeds[0])]
        change = np.array(row["incoming_change"])
        n = int(round(np.sqrt(change.size)))
        ax.imshow(change.reshape(n, n), origin="lower", extent=(-1, 1, -1, 1), cmap="RdBu",
                  vmin=-abs(change).max(), vmax=abs(change).max())
        scenario, _ = CONDITIONS[condition]
        fault_map = _map_for(scenario, row)
        if fault_map is not None:
            ax.contour(fault_map.axis, fault_map.axis, fault_map.reachable.astype(float), [0.5],
                       colors="k")
        share = row.get("inhibited_inside_share")
        shown = "–" if share is None else f"{share:.2f}"
        ax.set_title(f"{condition} seed {seeds[0]}: inhibited inside {shown}", fontsize=9)
    fig.suptitle("learned incoming-weight change (red: inhibited); black: edge of the "
                 "unreachable set", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "e4_maps.png", dpi=100)
    plt.close(fig)


def _map_for(scenario_name: str, row: dict):
    from srnn_drake.scenario import load_scenario

    timeline = load_scenario(scenario_name=scenario_name).timeline()
    fault = timeline.first_fault_time()
    if fault is None:
        return None
    first = next(iter(timeline.faults_at(fault).values()))
    lock = None
    if first.kind == "lock":
        lock = next((e["position"] for e in row["summary"].get("joint_faults", [])
                     if e["joint"] == first.joint and e["kind"] == "lock"), None)
        if lock is None:
            return None
    return _map(first.joint, first.kind, first.lower, first.upper, lock)
