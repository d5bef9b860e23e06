"""The online loop on the Drake station (the ``drake`` backend): build, simulate, summarize."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context

from srnn_drake.backends.result import Interruption, RunResult
from srnn_drake.builder import BuildOnlineLoop, OnlineLoop
from srnn_drake.core.weights import incoming_mean_change
from srnn_drake.scenario import Scenario
from srnn_drake.station.faults import JointFaults
from srnn_drake.station.obstacles import ObstacleSlots


def run_drake(scenario: Scenario, progress: Callable[[int, int], None] | None = None,
              html: bool = False, on_interrupt: Callable[[], None] | None = None
              ) -> RunResult:
    """Simulate the closed loop for ``scenario.simulation_duration`` seconds.

    One ``AdvanceTo`` per stretch between changes of the scenario's timeline
    (one in all without events): the Diagram records every segment itself. A watcher
    reports finished segments to ``progress`` and ends the run early on
    Ctrl-C or SIGTERM (the summary then says ``"complete": false``;
    ``on_interrupt`` is called at the first one).
    """
    meshcat = None
    if html:
        from srnn_drake.station.harness import StartMeshcat
        from srnn_drake.station.replay import OpenControls

        meshcat = StartMeshcat()
    loop = BuildOnlineLoop(scenario, meshcat)
    simulator = Simulator(loop.diagram)
    context = simulator.get_mutable_context()
    if meshcat is not None:
        loop.visualizer.StartRecording(set_transforms_while_recording=False)
    interruption = Interruption(on_interrupt)
    loop.segment_logger.set_watcher(_Watcher(loop, interruption, progress))
    wall_start, cpu_start = time.perf_counter(), time.process_time()
    with interruption, interruption.deferred():
        simulator.Initialize()
        phase_changes, fault_log = _simulate(simulator, loop)
        if not interruption.interrupted:
            simulator.AdvancePendingEvents()  # the events of the segment ending now
    wall_time = time.perf_counter() - wall_start
    cpu_time = time.process_time() - cpu_start
    loop.segment_logger.set_watcher(None)

    files = {}
    if meshcat is not None:
        loop.visualizer.StopRecording()
        loop.visualizer.PublishRecording()
        files["replay.html"] = OpenControls(meshcat.StaticHtml())
    result = collect_result(loop, context, wall_time, not interruption.interrupted, files,
                            phase_changes, cpu_time)
    if fault_log is not None:
        # Each joint-fault change as applied, with the joint's position then (rad).
        result.summary["joint_faults"] = fault_log
    if progress is not None and not interruption.interrupted:
        # The last segment is in the log only once the run has ended.
        progress(result.summary["segments"], result.summary["segments"])
    return result


def collect_result(loop: OnlineLoop, context: Context, wall_time: float, complete: bool,
                   files: dict[str, bytes | str] | None = None,
                   phase_changes: list[np.ndarray] | None = None,
                   cpu_time: float | None = None) -> RunResult:
    """The ``RunResult`` of a simulated ``context``: records, summary, weights, logs.

    ``files`` are extra run-folder files; ``phase_changes`` the mean incoming-weight
    change before each timeline change (``phase_weight_change`` in log.npz);
    ``wall_time`` and ``cpu_time`` the simulation's measured cost (s).
    """
    records, series = loop.records(context), loop.series(context)
    final_weights = loop.final_weights(context)
    summary = loop.summarize(context, records, series, final_weights, wall_time, complete,
                             cpu_time)
    incoming_change = (None if final_weights is None
                       else incoming_mean_change(final_weights, loop.initial_weights))
    files = dict(files or {})
    files["diagram.dot"] = loop.diagram.GetGraphvizString(max_depth=1)
    if phase_changes and incoming_change is not None:
        series["phase_weight_change"] = np.array(phase_changes + [incoming_change])
    return RunResult(loop.scenario, records, loop.initial_weights, final_weights,
                     incoming_change, loop.srnn, summary, loop.planning_leads(context),
                     extra_logs=series, extra_files=files,
                     occupancy=loop.occupancy(context), stops=loop.stops(context))


def _simulate(simulator: Simulator,
              loop: OnlineLoop) -> tuple[list[np.ndarray], list[dict] | None]:
    """Advance to the end of the run, changing the obstacles at each change of the timeline.

    Each change is applied in the running simulation at its time (a segment
    boundary): obstacles by ``ObstacleSlots``, so the safety stop sees them at
    once, a new via-point loop by ``ViaPointTask.ReplaceLoop``, joint faults by
    ``JointFaults`` (only the plant changes; docs/faults.md).
    Returns the mean incoming-weight change just before each change (SRNN
    only; the learning from the segment ending there may still be pending)
    and the joint faults' log (None without faults).
    """
    scenario = loop.scenario
    timeline = loop.timeline
    slots = ObstacleSlots(loop.station, scenario.station_config())
    context = simulator.get_mutable_context()
    faults = JointFaults(loop.station) if timeline.has_faults else None
    if faults is not None:
        faults.Apply(context, timeline.phases[0].faults)
    changes = []
    for before, now in zip(timeline.phases, timeline.phases[1:]):
        change_time = loop.clock.grid_time(now.start)
        if not _advance(simulator, loop, change_time, faults):
            return changes, None if faults is None else faults.log
        weights = loop.final_weights(context)
        if weights is not None:
            changes.append(incoming_mean_change(weights, loop.initial_weights))
        slots.apply(context, timeline.slots_at(now.start))
        if faults is not None:
            faults.Apply(context, now.faults)
        if now.via_offset != before.via_offset:
            loop.task.ReplaceLoop(context, now.via_offset, len(now.via_points))
    _advance(simulator, loop, loop.clock.grid_time(scenario.simulation_duration), faults)
    return changes, None if faults is None else faults.log


def _advance(simulator: Simulator, loop: OnlineLoop, end: float,
             faults: JointFaults | None) -> bool:
    """``AdvanceTo(end)``; while a limit fault's bound is wider than stated (the joint
    was beyond it), one segment at a time, tightening it at each boundary.  False when
    the watcher ended the run first."""
    context = simulator.get_context()
    while faults is not None and faults.Tighten(context):
        boundary = loop.clock.grid_time(loop.clock.segment_start(
            loop.clock.segment_at(context.get_time() + 1e-9) + 1))
        if boundary >= end - 1e-9:
            break
        simulator.AdvanceTo(boundary)
        if context.get_time() < boundary:
            return False
    simulator.AdvanceTo(end)
    return context.get_time() >= end


class _Watcher:
    """Called by the segment logger at every plan step: progress in logged segments, and
    the stop on a signal (the signal handlers only set the flag)."""

    def __init__(self, loop: OnlineLoop, interruption: Interruption,
                 progress: Callable[[int, int], None] | None) -> None:
        self._interruption = interruption
        self._progress = progress
        self._total = loop.clock.segment_at(loop.scenario.simulation_duration)
        self._reported = 0

    def __call__(self, logged: int) -> bool:
        if not self._interruption.interrupted and self._progress is not None \
                and logged > self._reported:
            self._reported = logged
            self._progress(logged, self._total)
        return self._interruption.interrupted
