"""What a run of either backend produced, for the run folder."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from srnn_drake.core.astar import OccupancyGrid
from srnn_drake.core.metrics import SegmentRecord
from srnn_drake.core.srnn import Srnn
from srnn_drake.scenario import Scenario


@dataclass
class RunResult:
    """Everything a run produced.

    The weight fields and ``srnn`` are None for the A* baseline
    (``scenario.method == "astar"``), which has ``occupancy`` instead.
    """

    scenario: Scenario
    records: list[SegmentRecord]
    initial_weights: np.ndarray | None
    weights: np.ndarray | None
    incoming_change: np.ndarray | None  # (K,) mean change of each neuron's incoming weights
    srnn: Srnn | None
    summary: dict
    planning_leads: np.ndarray
    # Backend-specific time series for log.npz (e.g. Drake's loggers).
    extra_logs: dict[str, np.ndarray] = field(default_factory=dict)
    # Files the backend wrote itself: name -> bytes or text (replay.html, diagram.dot).
    extra_files: dict[str, bytes | str] = field(default_factory=dict)
    # The baseline's occupancy grid at the end of the run (occupancy.npz).
    occupancy: OccupancyGrid | None = None
    # (M, 2) safety-stop positions the network experienced, the saved model's
    # stop memory (lifelong forgetting spares them); None when not tracked.
    stops: np.ndarray | None = None


class Interruption:
    """Context manager that turns Ctrl-C (and SIGTERM, see ``run.py``) into a flag.

    The loop inside stops where it was; the caller keeps the segments done so
    far and marks the run incomplete. ``notice`` is called once, at the first
    signal (the CLI says there what it does next).
    """

    def __init__(self, notice: Callable[[], None] | None = None) -> None:
        self.interrupted = False
        self._notice = notice

    def interrupt(self) -> None:
        """Raise the flag; the first time, call ``notice``."""
        if not self.interrupted:
            self.interrupted = True
            if self._notice is not None:
                self._notice()

    def __enter__(self) -> "Interruption":
        return self

    def __exit__(self, kind, value, traceback) -> bool:
        if kind is not None and issubclass(kind, KeyboardInterrupt):
            self.interrupt()
            return True
        return False

    @contextlib.contextmanager
    def deferred(self) -> Iterator["Interruption"]:
        """While inside, SIGINT and SIGTERM only set the flag (checked between steps by the driver).

        A KeyboardInterrupt raised inside a Drake event handler would abort
        the step half-way; the flag lets the simulator stop between steps.
        Off the main thread (where signals cannot be handled) nothing changes.
        """
        if threading.current_thread() is not threading.main_thread():
            yield self
            return

        def handler(signum, frame) -> None:
            self.interrupt()

        previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for sig, old in previous.items():
                signal.signal(sig, old)
