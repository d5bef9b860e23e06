"""Live mode: the online loop at real time in Meshcat, its obstacles changed by hand.

``run_live`` builds the loop with a few spare (parked) obstacle slots, paces
the Simulator at real time and advances it in short chunks; between chunks
it reads the Meshcat panel (``station.controls``) and applies what changed
at once with ``ObstacleSlots.apply`` (so the safety stop sees it in the next
step, not at a segment boundary). Every change is kept with its time;
the run folder's ``scenario.yaml`` records them as timeline ``events`` and
``summary.json`` as ``live.changes`` with their exact times.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses as dc
import sys
import time
from collections.abc import Callable

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context

from srnn_drake.backends.drake import collect_result
from srnn_drake.backends.result import Interruption, RunResult
from srnn_drake.builder import BuildOnlineLoop, OnlineLoop
from srnn_drake.cli import INTERRUPTED
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle, inside_any
from srnn_drake.core.timeline import Event, effective_time
from srnn_drake.scenario import Scenario
from srnn_drake.station.controls import (ADD, PAUSE, REMOVE, RESET, STOP, ControlState,
                                         MeshcatControls)
from srnn_drake.station.obstacles import ObstacleSlots

#: Parked obstacle slots added to the scenario's, so that "add obstacle" has room.
SPARE_SLOTS = 3
#: Simulated seconds between two reads of the controls.
CHUNK = 0.1


@dc.dataclass
class LiveChange:
    """One change made by hand: ``action`` is move, add, remove or reset_network."""

    time: float
    action: str
    slot: int | None = None
    obstacle: Obstacle | None = None

    def as_dict(self) -> dict:
        """The change for ``summary.json``."""
        out = {"time": round(self.time, 4), "action": self.action, "slot": self.slot}
        if self.obstacle is not None:
            out["center"] = [float(v) for v in self.obstacle.center]
            out["radius"] = float(self.obstacle.radius)
        return out


class LiveWorld:
    """The obstacle slots of a live run, the changes made and their timeline events.

    Slot i holds timeline obstacle ``index[i]`` (the scenario's obstacles first,
    then one new index per add, as ``core.timeline`` numbers them). A placement
    that covers a via point or the tool (grown by the tool radius) is refused,
    so the record is always a valid scenario.
    """

    def __init__(self, scenario: Scenario, slot_count: int) -> None:
        self._scenario = scenario
        first = [Obstacle(center=list(o.center), radius=o.radius) for o in scenario.obstacles]
        spare = slot_count - len(first)
        self.slots: list[Obstacle | None] = first + [None] * spare
        self._index: list[int | None] = list(range(len(first))) + [None] * spare
        self._next = len(first)
        self.changes: list[LiveChange] = []
        self._events: list[Event] = []

    def refusal(self, obstacle: Obstacle, tool: np.ndarray) -> str | None:
        """Why ``obstacle`` cannot be placed now (None: it can)."""
        via = np.asarray(self._scenario.via_points, dtype=float).reshape(
            -1, self._scenario.dim)
        covered = np.flatnonzero(inside_any(via, [obstacle], self._scenario.tool_radius))
        if covered.size:
            return f"it would cover via point {int(covered[0])}"
        if inside_any(np.asarray(tool, dtype=float), [obstacle], self._scenario.tool_radius):
            return "it would cover the tool"
        return None

    def move(self, now: float, slot: int, obstacle: Obstacle) -> None:
        """Slot ``slot`` (present) moves to / takes the size of ``obstacle``."""
        self.slots[slot] = obstacle
        self._Record(LiveChange(now, "move", slot, obstacle), Event(
            time=now, move_obstacle=self._index[slot], center=list(obstacle.center),
            radius=obstacle.radius))

    def add(self, now: float, slot: int, obstacle: Obstacle) -> None:
        """The parked slot ``slot`` gets ``obstacle`` (a new timeline index)."""
        self.slots[slot], self._index[slot] = obstacle, self._next
        self._next += 1
        self._Record(LiveChange(now, "add", slot, obstacle),
                     Event(time=now, add_obstacle=copy.deepcopy(obstacle)))

    def remove(self, now: float, slot: int) -> None:
        """Slot ``slot`` is parked."""
        self._Record(LiveChange(now, "remove", slot),
                     Event(time=now, remove_obstacle=self._index[slot]))
        self.slots[slot], self._index[slot] = None, None

    def reset(self, now: float) -> None:
        """The network went back to its prior (in the summary only: not a timeline event)."""
        self.changes.append(LiveChange(now, "reset_network"))

    def recorded(self, segments: int) -> Scenario:
        """The scenario of what ran: ``segments`` finished segments and the changes made.

        A change takes effect in a rerun at the next segment boundary (timeline
        rule); changes that would fall after the last finished segment are left out.
        """
        scenario = copy.deepcopy(self._scenario)
        segment = scenario.planner.steps * scenario.planner.step_duration
        scenario.simulation_duration = max(segments, 1) * segment
        last_start = (max(segments, 1) - 1) * segment
        scenario.events = [copy.deepcopy(e) for e in self._events
                           if effective_time(e.time, segment) <= last_start + 1e-9]
        return scenario

    def _Record(self, change: LiveChange, event: Event) -> None:
        self.changes.append(change)
        self._events.append(event)


def with_spare_slots(scenario: Scenario, spare: int) -> Scenario:
    """``scenario`` with ``spare`` more obstacle slots, parked from the start.

    Each is an obstacle added and removed at t = 0 (both fold into the first
    phase), which is how the timeline allots a station slot.
    """
    out = copy.deepcopy(scenario)
    first = len(scenario.obstacles)
    out.events = ([Event(time=0.0, add_obstacle=Obstacle(center=[0.0] * scenario.dim,
                                                         radius=0.01))
                   for _ in range(spare)]
                  + [Event(time=0.0, remove_obstacle=first + k) for k in range(spare)])
    return out


def check_live(scenario: Scenario, chunk: float = CHUNK) -> None:
    """Raise ConfigError for a scenario live mode cannot run (before Meshcat opens)."""
    if scenario.events:
        raise ConfigError("events: live mode changes the obstacles by hand; a scenario with "
                          f"timeline events is not supported (got {len(scenario.events)}; "
                          "allowed: none)")
    if not 0 < chunk <= 1.0:
        raise ConfigError(f"chunk must be in (0, 1] s, got {chunk}")


def run_live(scenario: Scenario, meshcat: Meshcat | None, *, chunk: float = CHUNK,
             spare_slots: int | None = None, realtime_rate: float = 1.0,
             controls: MeshcatControls | None = None,
             say: Callable[[str], None] = print,
             on_interrupt: Callable[[], None] | None = None) -> tuple[RunResult, str]:
    """Run ``scenario`` live in ``meshcat`` until its duration, the stop button or a signal.

    ``controls`` defaults to the Meshcat panel; anything with ``Read``, ``Show``
    and ``Close`` will do (a scripted panel in tests, where ``meshcat`` may be
    None: nothing is drawn). ``realtime_rate`` 0 runs as fast as possible.
    ``spare_slots`` None: ``SPARE_SLOTS``.
    Returns the result and how it ended:
    "duration", "stop button" or "signal" (Ctrl-C, SIGTERM; ``on_interrupt`` is
    called at the first one).
    """
    check_live(scenario, chunk)
    if spare_slots is None:
        spare_slots = SPARE_SLOTS
    loop = BuildOnlineLoop(with_spare_slots(scenario, spare_slots), meshcat)
    simulator = Simulator(loop.diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    slots = ObstacleSlots(loop.station, scenario.station_config())
    world = LiveWorld(scenario, slots.count)
    if controls is None:
        if meshcat is None:
            raise ConfigError("live mode needs a Meshcat or a control panel, got neither")
        controls = MeshcatControls(meshcat, world.slots, scenario.depth)
    end = loop.clock.grid_time(scenario.simulation_duration)
    interruption, ended, paused = Interruption(on_interrupt), "duration", False
    last_stop, active_wall = np.nan, 0.0
    with interruption, interruption.deferred():
        simulator.Initialize()
        while context.get_time() < end - 1e-9:
            if interruption.interrupted:
                ended = "signal"
                break
            tic = time.perf_counter()
            state = controls.Read()
            if state.clicks.get(STOP):
                ended = "stop button"
                break
            if state.clicks.get(PAUSE, 0) % 2:
                paused = not paused
                say(f"{'paused' if paused else 'running'} at {context.get_time():.2f} s")
                if not paused:
                    simulator.ResetStatistics()  # pacing restarts from now
            if _Apply(state, world, loop, context, controls, say):
                slots.apply(context, world.slots)
            if paused:
                time.sleep(chunk)
                continue
            # On the chunk grid (k * chunk), so that change times do not drift.
            chunks = np.floor(context.get_time() / chunk + 1e-6) + 1
            simulator.AdvanceTo(min(chunks * chunk, end))
            last_stop = _ReportStop(loop, context, last_stop, say)
            active_wall += time.perf_counter() - tic
        if ended == "duration" and not interruption.interrupted:
            simulator.AdvancePendingEvents()  # the events of the segment ending now
    if interruption.interrupted:
        ended = "signal"
    controls.Close()
    segments = len(loop.planning_leads(context))
    recorded = dc.replace(loop, scenario=world.recorded(segments))
    result = collect_result(recorded, context, active_wall, complete=ended == "duration")
    # Simulated time advanced (with the unfinished segment) over wall time running.
    result.summary["requested_duration_s"] = scenario.simulation_duration
    result.summary["realtime_factor"] = (context.get_time() / active_wall if active_wall > 0
                                         else None)
    result.summary["live"] = {
        "ended_by": ended, "chunk_s": chunk, "spare_slots": spare_slots,
        "target_realtime_rate": realtime_rate, "sim_time_advanced_s": context.get_time(),
        "wall_time_running_s": active_wall,
        "changes": [c.as_dict() for c in world.changes]}
    return result, ended


def _Apply(state: ControlState, world: LiveWorld, loop: OnlineLoop, context: Context,
           controls: MeshcatControls, say: Callable[[str], None]) -> bool:
    """Applies one poll of the panel to ``world``; True when an obstacle changed."""
    now = context.get_time()
    tool = loop.station.GetOutputPort("tool_position").Eval(
        loop.station.GetMyContextFromRoot(context))
    changed = False
    for slot, (current, wanted) in enumerate(zip(world.slots, state.sliders)):
        if current is None or (list(current.center) == list(wanted.center)
                               and current.radius == wanted.radius):
            continue
        refused = world.refusal(wanted, tool)
        if refused:
            say(f"obstacle {slot} not moved: {refused}")
            controls.Show(slot, current)
            continue
        world.move(now, slot, wanted)
        say(f"obstacle {slot} moved to {_Where(wanted)} at {now:.2f} s")
        changed = True
    for _ in range(state.clicks.get(ADD, 0)):
        parked = [i for i, o in enumerate(world.slots) if o is None]
        refused = ("no parked slot left" if not parked
                   else world.refusal(state.sliders[parked[0]], tool))
        if refused:
            say(f"obstacle not added: {refused}")
            continue
        world.add(now, parked[0], state.sliders[parked[0]])
        say(f"obstacle {parked[0]} added at {_Where(state.sliders[parked[0]])} at {now:.2f} s")
        changed = True
    for _ in range(state.clicks.get(REMOVE, 0)):
        present = [i for i, o in enumerate(world.slots) if o is not None]
        if not present:
            say("no obstacle to remove")
            continue
        world.remove(now, present[-1])
        say(f"obstacle {present[-1]} removed at {now:.2f} s")
        changed = True
    if state.clicks.get(RESET):
        if loop.learner is None:
            say("reset network: the A* baseline has no network")
        else:
            loop.learner.SetWeights(context, loop.srnn.initial_weights())
            world.reset(now)
            say(f"network reset to its prior at {now:.2f} s")
    return changed


def _ReportStop(loop: OnlineLoop, context: Context, last: float,
                say: Callable[[str], None]) -> float:
    """Says where a new safety stop fired; returns the latest stop time."""
    station_context = loop.station.GetMyContextFromRoot(context)
    stop = float(loop.station.GetOutputPort("stop_time").Eval(station_context)[0])
    if np.isfinite(stop) and stop != last:
        contact = loop.station.GetOutputPort("contact_point").Eval(station_context)
        say(f"safety stop at {stop:.3f} s, contact at "
            f"({', '.join(f'{v:.3f}' for v in contact)})")
        return stop
    return last


def _Where(obstacle: Obstacle) -> str:
    return (f"({', '.join(f'{v:.2f}' for v in obstacle.center)}) "
            f"radius {obstacle.radius:.2f}")


def live_command(args: argparse.Namespace) -> int:
    """``srnn-drake live``: Meshcat on localhost, the URL printed, the run folder at the end.

    Every input is checked before Meshcat opens.
    """
    from srnn_drake.run import StopHandling, prepare_run
    from srnn_drake.run_folder import write_run_folder
    from srnn_drake.station.harness import StartMeshcat

    scenario, out = prepare_run(args, check_live)
    meshcat = StartMeshcat(args.port)

    def say(line: str) -> None:
        print(line, flush=True)

    say(f"srnn-drake live: open {meshcat.web_url()} (Ctrl-C or the stop button ends it)")
    stop = StopHandling(out, "live run")
    with stop.installed():
        result, ended = run_live(scenario, meshcat, say=say, on_interrupt=stop.notice)
        stop.writing = True
        folder = write_run_folder(result, out, replace=args.force)
    print(f"srnn-drake live: ended by {ended} after {result.summary['sim_time_s']:g} "
          f"simulated s; run folder {folder}", file=sys.stderr, flush=True)
    print(folder / "summary.json", flush=True)
    return INTERRUPTED if ended == "signal" else 0
