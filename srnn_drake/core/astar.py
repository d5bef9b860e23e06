"""The classical baseline planner: an occupancy grid learned from contacts, and A*.

What a roboticist would use instead of the spiking network: an
occupancy grid over the same normalized workspace square [-1, 1]^2, A* from
the actual tool position to the active via point, and the cells around every
safety-stop contact marked blocked. Replanning every segment from where the
tool really is makes it the same model-predictive loop as the SRNN's.

Information rule (as for the SRNN learner): the baseline knows nothing about
the obstacles except where the safety stop halted the tool and which way the
tool was moving then.

The grid lives in the tool's configuration space (cells are tool-centre
positions). A contact at tool centre p, moving along the unit direction d,
touched the obstacle at c = p + tool_radius * d. The baseline assumes the
obstacle there is a disc of radius ``block_radius`` touching c from beyond,
centred at q = c + block_radius * d; every cell whose centre lies within
``block_radius + tool_radius + cell_size`` of q becomes blocked (one cell of
clearance, so the cell of p itself is always blocked, while most of the free
space the tool came through stays free). Without a direction (a stop while
standing still), the disc is centred on p.

Blocked cells are not walls but very expensive (``BLOCKED_COST`` per unit of
length, up to twice that towards a disc's centre), so a path always exists:
after a stop the tool stands just inside its own contact's disc and leaves it
outwards (straight away from the obstacle: smoothing starts only at the first
free cell, so the escape is not cut short along the obstacle's rim); and when
every route to the via point is blocked (the via point enclosed by contacts),
the path is the one through the fewest and shallowest blocked cells, so the
arm keeps probing the least-blocked way (each new contact refines the map)
until the via point is reached or the task's timeout skips it. ``PathResult.blocked`` says when a
path crosses blocked cells other than the ones it starts in.

In a 3-D workspace (depth d > 0) the grid is a box of cells of the same side
over [-1, 1]^2 x [-d/2, d/2], A* is 26-connected (a move past a blocked cell
of the cube it crosses counts as entering it), the heuristic is the
Euclidean distance and a contact blocks a ball: the same rules in 3-D.

Note: no ``from __future__ import annotations`` here, since ``AstarParams``
is a scenario field read by Drake's ``yaml_load_typed``.
"""

import heapq
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from srnn_drake.core.errors import ConfigError, ModelFileError
from srnn_drake.core.plan import MentalPlan

# Cost per unit of length through a blocked cell (free cells cost 1), times
# (1 + depth), depth in (0, 1] growing towards the centre of the blocking disc:
# any free detour inside the square (length < ~10) is cheaper than one blocked
# cell, and an escape from blocked cells heads outwards.
BLOCKED_COST = 1000.0

# Default speed, normalized units per 50 ms step (0.0215 = 13 cm/s): the SRNN's
# mean planned step length in free space, mean |x_{t+1} - x_t| over all plan
# rows of log.npz, seeds 0-4 of
#   srnn-drake run --backend kinematic --scenario free_space --seed S
# measured 0.02147 (0.0212-0.0216 per seed). So both planners command the same
# mean speed; the SRNN travels at 0.0246 per step away from via points
# (rows > 0.2 from every via point) and slows near them, the baseline keeps
# its speed and holds at a reached via point until the segment ends. In free
# space the two then reach 18.6 (baseline) and 19.5 (SRNN) via points per
# minute (docs/baseline.md).
SRNN_FREE_SPACE_SPEED = 0.0215


@dataclass
class AstarParams:
    """The baseline planner: grid resolution, how much a contact blocks, speed.

    A plain mutable dataclass, a field of the YAML scenario.
    """

    # Side of a grid cell, normalized units: the square holds round(2 / cell_size)
    # cells per side (0.05 -> 40 x 40 = 1.5 cm cells).
    cell_size: float = 0.05
    # Radius (normalized units) of the obstacle disc assumed beyond each
    # touched point; the tool radius is added on top (configuration space).
    # 0.1 = 3 cm: the baseline knows no obstacle sizes, so it blocks a small
    # disc per contact and maps larger obstacles from several contacts.
    block_radius: float = 0.1
    # Planned speed, normalized units per plan step (see SRNN_FREE_SPACE_SPEED).
    speed: float = SRNN_FREE_SPACE_SPEED
    # Shortcut the 8-connected grid path by line of sight (string pulling).
    smoothing: bool = True
    # A previous run's occupancy.npz to start from (e.g. E2 after E1, as the
    # SRNN starts from E1's model); null starts from an empty grid.
    initial_occupancy: Optional[str] = None
    # Clear every contact mark once no via point has been reached for this
    # long (s), and again after each further such period of no progress;
    # 0 never clears (marks are permanent). The analogue of the network's
    # progress-gated forgetting (learner.forget_after).
    clear_after: float = 0.0

    def validate(self) -> None:
        """Raises ConfigError naming the first field outside its allowed range."""
        if not 0.01 <= self.cell_size <= 0.5:
            raise ConfigError(f"astar.cell_size must be in [0.01, 0.5], got {self.cell_size}")
        if not 0.0 <= self.block_radius <= 1.0:
            raise ConfigError(
                f"astar.block_radius must be in [0, 1], got {self.block_radius}")
        if not 0.0 < self.speed <= 0.5:
            raise ConfigError(f"astar.speed must be in (0, 0.5], got {self.speed}")
        if not 0.0 <= self.clear_after < math.inf:
            raise ConfigError(
                f"astar.clear_after must be >= 0 s (0: never), got {self.clear_after}")
        if self.initial_occupancy is not None and not Path(self.initial_occupancy).is_file():
            raise ConfigError(
                f"astar.initial_occupancy {self.initial_occupancy} is not a file")


@dataclass
class PathResult:
    """A planned path and what it crosses.

    Attributes:
        points: (M, 2) polyline from the start to the goal (both exact).
        cells: grid cells (flat indices) of the raw A* path, start to goal.
        blocked: True when the path crosses blocked cells other than the
            blocked cells it starts in (no free route was found).
    """

    points: np.ndarray
    cells: list[int]
    blocked: bool


class OccupancyGrid:
    """Blocked cells of an n x n grid over [-1, 1]^2, learned from contacts.

    Cell (row, col) = flat index ``row * n + col`` covers x in
    [-1 + col * h, -1 + (col + 1) * h], y likewise with ``row`` (h = 2 / n).
    """

    def __init__(self, params: AstarParams, tool_radius: float,
                 depth: np.ndarray | None = None, workspace_depth: float = 0.0) -> None:
        """Args: depth: a previous grid's ``depth`` (cells,), e.g. from Drake state;
        workspace_depth: the 3-D box's depth (normalized units; 0: the plane)."""
        params.validate()
        self.params = params
        self.tool_radius = float(tool_radius)
        self.n = int(round(2.0 / params.cell_size))
        self.cell = 2.0 / self.n
        axis = -1.0 + self.cell * (np.arange(self.n) + 0.5)
        # Cells along the depth axis (3-D), at the same side, centred on the plane.
        self.layers = max(1, int(round(workspace_depth / self.cell))) if workspace_depth > 0 \
            else 0
        if self.layers:
            z = self.cell * (np.arange(self.layers) - 0.5 * (self.layers - 1))
            zs, ys, xs = np.meshgrid(z, axis, axis, indexing="ij")
            self.centers = np.column_stack([xs.ravel(), ys.ravel(), zs.ravel()])
            self._low = np.array([-1.0, -1.0, -0.5 * self.layers * self.cell])
            self._counts = np.array([self.n, self.n, self.layers])
        else:
            xs, ys = np.meshgrid(axis, axis)
            self.centers = np.column_stack([xs.ravel(), ys.ravel()])
        # depth[c] in [0, 1]: 0 free; > 0 blocked, 1 at a blocking disc's centre.
        self.depth = np.zeros(len(self.centers))
        if depth is not None:
            self.depth[:] = np.clip(np.asarray(depth, dtype=float).ravel(), 0.0, 1.0)
        self.contacts: list[np.ndarray] = []
        # Clears made during the current stall (see clear_if_stalled); public so
        # that a framework holding the grid as numbers can keep it too.
        self.stall_clears = 0

    @property
    def blocked(self) -> np.ndarray:
        """(n * n,) bool: the cells blocked by contacts."""
        return self.depth > 0.0

    def clear_if_stalled(self, stalled_for: float) -> bool:
        """Clear the marks after each ``clear_after`` seconds of no progress; True if cleared.

        Args:
            stalled_for: seconds since a via point was last reached.
        """
        after = self.params.clear_after
        if after <= 0.0:
            return False
        if stalled_for < after:
            self.stall_clears = 0
            return False
        if stalled_for < after * (self.stall_clears + 1):
            return False
        self.stall_clears += 1
        self.depth[:] = 0.0
        return True

    def cell_of(self, point: np.ndarray) -> int:
        """Flat index of the cell containing ``point`` (clipped to the square)."""
        if self.layers:
            return int(self.cells_of(np.asarray(point, float)[None])[0])
        col, row = np.clip(np.floor((np.asarray(point, float) + 1.0) / self.cell),
                           0, self.n - 1).astype(int)
        return int(row * self.n + col)

    def mark_contact(self, position: np.ndarray,
                     direction: np.ndarray | None = None) -> np.ndarray:
        """Block the cells around a safety-stop contact; returns the touched point.

        Args:
            position: tool centre at the stop.
            direction: the tool's motion when it stopped; without one (or a
                zero one) the touched point is the tool centre itself.
        """
        touched = np.asarray(position, dtype=float).copy()
        centre = touched
        if direction is not None:
            norm = float(np.linalg.norm(direction))
            if norm > 1e-9:
                unit = np.asarray(direction, float) / norm
                touched = touched + self.tool_radius * unit
                centre = touched + self.params.block_radius * unit
        reach = self.params.block_radius + self.tool_radius + self.cell
        distance = np.linalg.norm(self.centers - centre, axis=1)
        depth = np.where(distance <= reach, 1.0 - distance / (reach + self.cell), 0.0)
        depth[self.cell_of(centre)] = max(depth[self.cell_of(centre)], 1.0 - 1e-9)
        np.maximum(self.depth, depth, out=self.depth)
        self.contacts.append(touched)
        return touched

    def plan_path(self, start: np.ndarray, goal: np.ndarray) -> PathResult:
        """Cheapest 8-connected path from ``start`` to ``goal`` (A*, octile heuristic).

        Moves cost their length, times ``BLOCKED_COST`` when they enter a
        blocked cell; a diagonal move past a blocked orthogonal neighbour
        counts as entering it (no corner cutting).
        """
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        search = self._astar_3d if self.layers else self._astar
        cells = search(self.cell_of(start), self.cell_of(goal))
        starting = self._starting_blocked(cells)
        blocked = any(self.depth[c] > 0.0 for c in cells[len(starting):])
        points = np.vstack([start, self.centers[cells[1:-1]], goal]) if len(cells) > 1 \
            else np.vstack([start, goal])
        if self.params.smoothing:
            # Keep the escape from blocked start cells as A* found it (outwards).
            first_free = min(len(starting), len(points) - 1)
            points = np.vstack([points[:first_free],
                                self._smooth(points[first_free:], cells[first_free:])])
        return PathResult(points, cells, blocked)

    def plan(self, start: np.ndarray, goal: np.ndarray, steps: int,
             step_duration: float, start_time: float = 0.0) -> tuple[MentalPlan, PathResult]:
        """A mental plan walking the A* path at ``params.speed`` per step.

        Row 0 is ``start``; the plan holds at the goal once it gets there.
        """
        path = self.plan_path(start, goal)
        rows = walk(path.points, self.params.speed, steps)
        return MentalPlan(rows, start_time, step_duration), path

    def _astar(self, source: int, target: int) -> list[int]:
        n, depth = self.n, self.depth
        diagonal = math.sqrt(2.0) - 2.0
        tr, tc = divmod(target, n)

        def heuristic(cell: int) -> float:
            r, c = divmod(cell, n)
            dr, dc = abs(r - tr), abs(c - tc)
            return self.cell * (dr + dc + diagonal * min(dr, dc))

        moves = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]

        def steps(cell: int):
            r, c = divmod(cell, n)
            for dr, dc in moves:
                rr, cc = r + dr, c + dc
                if not (0 <= rr < n and 0 <= cc < n):
                    continue
                nxt = rr * n + cc
                length = self.cell * (1.4142135623730951 if dr and dc else 1.0)
                into = depth[nxt]
                if dr and dc:  # no corner cutting past a blocked neighbour
                    into = max(into, depth[r * n + cc], depth[rr * n + c])
                yield nxt, length * (BLOCKED_COST * (1.0 + into) if into > 0.0 else 1.0)

        return best_first(source, target, heuristic, steps)

    def _moves_3d(self) -> tuple[np.ndarray, np.ndarray, list[float]]:
        """(neighbour (cells, 26), span (cells, 26, 7), lengths): each move's target
        cell (-1 off the box), the cells of the cube it spans (every partial move;
        ``cells`` pads), and its length. Built once per grid."""
        if getattr(self, "_moves", None) is None:
            cells = len(self.centers)
            index = np.column_stack(np.unravel_index(np.arange(cells), self._shape()))[:, ::-1]
            moves = [np.array(m) - 1 for m in np.ndindex(3, 3, 3) if m != (1, 1, 1)]
            strides = np.array([1, self.n, self.n * self.n])
            neighbour = np.full((cells, len(moves)), -1, dtype=np.intp)
            span = np.full((cells, len(moves), 7), cells, dtype=np.intp)
            for j, move in enumerate(moves):
                there = index + move
                inside = np.all((there >= 0) & (there < self._counts), axis=1)
                neighbour[inside, j] = there[inside] @ strides
                parts = [move * np.array(b) for b in np.ndindex(2, 2, 2)
                         if any(b) and any(move * b)]
                for slot, part in enumerate(parts):
                    span[inside, j, slot] = (index[inside] + part) @ strides
            lengths = [self.cell * float(np.linalg.norm(m)) for m in moves]
            self._moves = (neighbour, span, lengths)
        return self._moves

    def _shape(self) -> tuple[int, ...]:
        return (self.layers, self.n, self.n) if self.layers else (self.n, self.n)

    def _astar_3d(self, source: int, target: int) -> list[int]:
        """``_astar`` on the 3-D box: 26 neighbours, Euclidean heuristic; a move that
        changes several coordinates enters the most blocked cell of the cube it spans."""
        neighbour, span, lengths = self._moves_3d()
        into_all = np.append(self.depth, 0.0)[span].max(axis=2)
        heuristic_all = np.linalg.norm(self.centers - self.centers[target], axis=1)

        def steps(cell: int):
            for nxt, into, length in zip(neighbour[cell].tolist(), into_all[cell].tolist(),
                                         lengths):
                if nxt >= 0:
                    yield nxt, length * (BLOCKED_COST * (1.0 + into) if into > 0.0 else 1.0)

        return best_first(source, target, lambda cell: float(heuristic_all[cell]), steps)

    def _starting_blocked(self, cells: list[int]) -> list[int]:
        """The leading run of blocked cells of a path (where it escapes from)."""
        run = []
        for c in cells:
            if not self.depth[c] > 0.0:
                break
            run.append(c)
        return run

    def cells_of(self, points: np.ndarray) -> np.ndarray:
        """Flat cell indices of points (M, D), clipped to the square (box)."""
        if self.layers:
            idx = np.clip(np.floor((np.asarray(points, float) - self._low) / self.cell), 0,
                          self._counts - 1).astype(np.intp)
            return idx[:, 0] + self.n * (idx[:, 1] + self.n * idx[:, 2])
        idx = np.clip(np.floor((np.asarray(points, float) + 1.0) / self.cell), 0, self.n - 1)
        return (idx[:, 1] * self.n + idx[:, 0]).astype(np.intp)

    def _clear(self, a: np.ndarray, b: np.ndarray, allowed: np.ndarray) -> bool:
        """True when the segment a -> b crosses only free cells or ``allowed`` ones.

        Samples every 1/8 cell: only corners thinner than that can be missed,
        well inside the one cell of clearance every contact adds.
        """
        samples = max(2, int(np.ceil(np.linalg.norm(b - a) / (0.125 * self.cell))) + 1)
        s = np.linspace(0.0, 1.0, samples)[:, None]
        cells = self.cells_of(a + s * (b - a))
        return not np.any((self.depth[cells] > 0.0) & ~allowed[cells])

    def _smooth(self, points: np.ndarray, cells: list[int]) -> np.ndarray:
        """Greedy string pulling: from each kept point, jump to the farthest visible one.

        Blocked cells of the raw path itself (an unavoidable crossing) stay allowed.
        """
        allowed = np.zeros(len(self.centers), dtype=bool)
        allowed[cells] = True
        kept = [0]
        while kept[-1] < len(points) - 1:
            i = kept[-1]
            j = len(points) - 1
            while j > i + 1 and not self._clear(points[i], points[j], allowed):
                j -= 1
            kept.append(j)
        return points[kept]

    def arrays(self) -> dict[str, np.ndarray]:
        """The grid for ``occupancy.npz``: blocked and depth (n, n) [row = y, col = x],
        the touched points."""
        shape = self._shape()
        return {"blocked": self.blocked.reshape(shape),
                "depth": self.depth.reshape(shape).copy(),
                "cell_size": np.array(self.cell),
                "block_radius": np.array(self.params.block_radius),
                "tool_radius": np.array(self.tool_radius),
                "contacts": np.array(self.contacts, dtype=float).reshape(
                    -1, self.centers.shape[1])}


def best_first(source: int, target: int, heuristic, steps) -> list[int]:
    """A*: the cheapest path of cells from ``source`` to ``target`` (both included).

    ``heuristic(cell)``: an admissible estimate of the cost to the target;
    ``steps(cell)``: (neighbour, cost) of every move from ``cell``. Equal
    priorities pop in insertion order (deterministic).
    """
    cost = {source: 0.0}
    parent = {source: -1}
    # (f, tie-breaker, cell): equal f pops in insertion order, deterministic.
    frontier = [(heuristic(source), 0, source)]
    counter = 1
    done = set()
    while frontier:
        _, _, cell = heapq.heappop(frontier)
        if cell == target:
            break
        if cell in done:
            continue
        done.add(cell)
        for nxt, step in steps(cell):
            new = cost[cell] + step
            if new < cost.get(nxt, math.inf):
                cost[nxt], parent[nxt] = new, cell
                heapq.heappush(frontier, (new + heuristic(nxt), counter, nxt))
                counter += 1
    path = [target]
    while parent[path[-1]] != -1:
        path.append(parent[path[-1]])
    return path[::-1]


def initial_grid(params: AstarParams, tool_radius: float,
                 workspace_depth: float = 0.0) -> OccupancyGrid:
    """An empty grid, or the one saved in ``params.initial_occupancy``.

    Raises:
        ModelFileError: the file is unreadable or its grid has another size.
    """
    grid = OccupancyGrid(params, tool_radius, workspace_depth=workspace_depth)
    if params.initial_occupancy is None:
        return grid
    try:
        with np.load(params.initial_occupancy) as data:
            depth, contacts = data["depth"], data["contacts"]
    except (OSError, KeyError, ValueError) as exc:
        raise ModelFileError(f"cannot read occupancy grid {params.initial_occupancy}: "
                             f"{exc}") from None
    shape = grid.arrays()["depth"].shape
    if depth.shape != shape:
        raise ModelFileError(
            f"occupancy grid {params.initial_occupancy} is "
            f"{' x '.join(map(str, depth.shape))} cells; astar.cell_size {params.cell_size} "
            f"needs {' x '.join(map(str, shape))}")
    grid = OccupancyGrid(params, tool_radius, depth, workspace_depth)
    grid.contacts = [c.copy() for c in
                     np.asarray(contacts, float).reshape(-1, grid.centers.shape[1])]
    return grid


def walk(points: np.ndarray, speed: float, steps: int) -> np.ndarray:
    """Positions (steps + 1, D) along a polyline at ``speed`` per step, holding at its end."""
    points = np.asarray(points, dtype=float)
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    keep = np.concatenate([[True], lengths > 1e-12])
    points, lengths = points[keep], lengths[lengths > 1e-12]
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    s = np.minimum(speed * np.arange(steps + 1), arc[-1])
    rows = np.empty((steps + 1, points.shape[1]))
    for k in range(points.shape[1]):
        rows[:, k] = np.interp(s, arc, points[:, k])
    rows[0] = points[0]
    return rows
