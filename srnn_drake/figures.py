"""Paper-style figures of a run: paths, dissonance over time, weight-change map.

A 3-D run is drawn as its projection on the x-y plane (the board): paths and
stops by their first two coordinates, obstacles by their outline seen along
the depth axis, and the weight-change map as the most negative change over
the depth layers of each (x, y) column. Its learned map is also drawn in all
three projections, x-y, x-z and y-z (``plot_weight_change_projections``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap, Normalize, TwoSlopeNorm  # noqa: E402

from srnn_drake.core.geometry import Obstacle  # noqa: E402
from srnn_drake.core.metrics import SegmentRecord  # noqa: E402

EARLY_SEGMENTS = 15
#: Metres per normalized workspace unit (the default 60 x 60 cm square).
METRES_PER_UNIT = 0.30
# Stops closer than this (units) share one marker, labelled with their count.
_SAME_PLACE = 0.03
# Seconds shown before the first and after the last collision in the zoom.
_ZOOM_MARGIN = (2.0, 3.0)


def label_workspace_axes(ax, metres_per_unit: float = METRES_PER_UNIT) -> None:
    """x / y labels in normalized units, with what a unit is in the world."""
    scale = f"units, 1 unit = {metres_per_unit:.2f} m"
    ax.set_xlabel(f"x ({scale})")
    ax.set_ylabel(f"y ({scale})")


def obstacle_patch(obstacle: Obstacle, axes: tuple[int, int] = (0, 1), **style):
    """The obstacle's outline on the plane of two ``axes`` (default x-y): a circle (disc,
    sphere) or a rectangle."""
    axes = list(axes)
    centre = np.asarray(obstacle.center, dtype=float)[axes]
    if obstacle.size is None:
        return plt.Circle(centre, obstacle.radius, **style)
    width, height = np.asarray(obstacle.size, dtype=float)[axes]
    return plt.Rectangle(centre - 0.5 * np.array([width, height]), width, height, **style)


def draw_workspace(ax, via_points: np.ndarray, obstacles: Sequence[Obstacle],
                   metres_per_unit: float = METRES_PER_UNIT) -> None:
    """Obstacles, the via-point loop and the via points on a labelled [-1, 1]^2 square."""
    for obstacle in obstacles:
        ax.add_patch(obstacle_patch(obstacle, color="tab:red", alpha=0.5))
    loop = np.vstack([via_points, via_points[:1]])
    ax.plot(loop[:, 0], loop[:, 1], ":", color="0.6", lw=0.8)
    ax.plot(via_points[:, 0], via_points[:, 1], "s", color="k", ms=6, label="via points")
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_aspect("equal")
    label_workspace_axes(ax, metres_per_unit)


def draw_stops(ax, stops: np.ndarray, radius: float = _SAME_PLACE) -> None:
    """One marker per place the arm was stopped: a cross, or a disc with the count inside.

    The count sits inside its own disc (never beside a cross, where "x 2" reads as a
    square), and places closer than ``radius`` share one marker.
    """
    for point, count in zip(*group_points(stops, radius)):
        if count == 1:
            ax.plot(point[0], point[1], "x", color="k", ms=5)
        else:
            ax.plot(point[0], point[1], "o", mfc="white", mec="k", ms=11, mew=1.0)
            ax.annotate(f"{count}", point, ha="center", va="center", fontsize=7,
                        fontweight="bold")


def group_points(points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Points chained within ``radius`` of each other merged: (centres, counts).

    Single linkage: a point joins every group it is near, so no two groups' markers
    overlap (merging into a group's first point alone left near misses as two markers).
    """
    points = np.asarray(points, dtype=float)
    points = points.reshape(-1, points.shape[-1] if points.size else 2)[:, :2]
    group = np.arange(len(points))
    near = np.linalg.norm(points[:, None] - points[None], axis=-1) <= radius
    changed = True
    while changed:  # spread the smallest index through every chain of near points
        smallest = np.where(near, group[None, :], len(points)).min(axis=1)
        changed = bool((smallest < group).any())
        group = np.minimum(group, smallest)
    labels = list(dict.fromkeys(group.tolist()))
    means = np.array([points[group == g].mean(axis=0) for g in labels]).reshape(-1, 2)
    return means, np.array([(group == g).sum() for g in labels], dtype=int)


def plot_paths(path: Path, records: Sequence[SegmentRecord], via_points: np.ndarray,
               obstacles: Sequence[Obstacle], title: str,
               metres_per_unit: float = METRES_PER_UNIT) -> None:
    """Mental (left) and executed (right) paths; first segments blue, the rest orange."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.4), constrained_layout=True)
    for ax, key, name in ((axes[0], "plan", "mental plans"), (axes[1], "executed", "executed")):
        draw_workspace(ax, via_points, obstacles, metres_per_unit)
        draw_plans(ax, [getattr(record, key) for record in records])
        stops = np.array([r.executed[r.stop_step] for r in records if r.stop_step is not None])
        if key == "executed" and stops.size:
            draw_stops(ax, stops)
            ax.plot([], [], "x", color="k", ms=5, label="safety stops (count)")
        ax.plot([], [], color="tab:blue", label=f"segments 1-{EARLY_SEGMENTS}")
        ax.plot([], [], color="tab:orange", label="later segments")
        ax.set_title(name)
        ax.legend(loc="lower center", fontsize=7, ncol=2)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_dissonance(path: Path, records: Sequence[SegmentRecord], threshold: float,
                    step_duration: float, title: str, unit: str = "units",
                    cap: float | None = None) -> None:
    """``dissonance_figure`` saved to ``path``."""
    fig = dissonance_figure(records, threshold, step_duration, title, unit, cap)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def dissonance_figure(records: Sequence[SegmentRecord], threshold: float,
                      step_duration: float, title: str, unit: str = "units",
                      cap: float | None = None):
    """Cognitive dissonance of every step over time, with the learning threshold.

    ``cap`` (the learner's alpha_max) is drawn and named: a curve flat at it is clipped.

    With collisions, a second panel zooms on them (first to last within 30 s),
    where contacts seconds apart show as separate spikes.
    """
    stops = np.array([r.stop_time for r in records if r.stop_time is not None])
    panels = 2 if stops.size else 1
    fig, axes = plt.subplots(panels, 1, figsize=(9, 3.2 * panels), constrained_layout=True,
                             squeeze=False)
    times = alpha = np.zeros(0)
    if records:
        times = np.concatenate([r.start_time + step_duration * np.arange(1, r.alpha.size + 1)
                                for r in records])
        alpha = np.concatenate([r.alpha for r in records])
    for ax in axes[:, 0]:
        ax.plot(times, alpha, color="tab:blue", lw=0.8, label="dissonance (gated)")
        ax.plot(stops, np.zeros(stops.size), "|", color="tab:red", ms=10, label="safety stops")
        ax.axhline(threshold, color="k", ls="--", lw=0.8, label=f"threshold {threshold}")
        if cap is not None:
            ax.axhline(cap, color="tab:gray", ls=":", lw=1.0,
                       label=f"cap alpha_max {cap:g} (larger values are clipped to it)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"alpha_t ({unit})")
    axes[0, 0].set_title(title)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    if stops.size:
        zoom = axes[1, 0]
        first = float(stops.min())
        last = float(stops[stops <= first + 30.0].max())
        zoom.set_xlim(first - _ZOOM_MARGIN[0], last + _ZOOM_MARGIN[1])
        inside = stops[(stops >= first) & (stops <= last)]
        zoom.set_title(f"zoom on the collisions: {inside.size} stop(s) "
                       f"in {first:.1f}-{last:.1f} s")
    return fig


def draw_weight_change(ax, incoming_mean: np.ndarray, grid_size: int,
                       obstacles: Sequence[Obstacle],
                       label: str = "mean incoming weight change (nats)",
                       via_points: np.ndarray | None = None,
                       metres_per_unit: float = METRES_PER_UNIT) -> None:
    """The per-neuron mean incoming-weight change as a map, obstacles and via points drawn.

    The colours span the data's own range on each side of zero (white), so a
    map that only lost weight still uses the whole blue scale.
    """
    field = np.asarray(incoming_mean).reshape(-1, grid_size, grid_size).min(axis=0)
    low, high, cmap, norm = _ChangeScale(field)
    image = ax.imshow(field, origin="lower", extent=(-1, 1, -1, 1), cmap=cmap,
                      norm=norm, interpolation="nearest")
    for obstacle in obstacles:
        ax.add_patch(obstacle_patch(obstacle, fill=False, color="k", lw=1.2))
    _DrawVia(ax, via_points, (0, 1))
    label_workspace_axes(ax, metres_per_unit)
    _ChangeBar(ax, image, label, low, high)


def _ChangeScale(field: np.ndarray):
    """(low, high, colour map, norm) of a weight-change map: the data's own range on each
    side of zero (white)."""
    low, high = min(float(field.min()), 0.0), max(float(field.max()), 0.0)
    if low < 0.0 < high:
        cmap, norm = plt.get_cmap("RdBu_r"), TwoSlopeNorm(0.0, low, high)
    elif high > 0.0:  # gains only: the red half of the scale, white at zero
        cmap, norm = _HalfMap(0.5, 1.0), Normalize(0.0, high)
    else:  # losses only (or nothing): the blue half
        cmap, norm = _HalfMap(0.0, 0.5), Normalize(min(low, -1e-12), 0.0)
    return low, high, cmap, norm


def _ChangeBar(ax, image, label: str, low: float, high: float) -> None:
    bar = ax.figure.colorbar(image, ax=ax, label=label)
    # Ticks at both ends and zero: the default locator leaves a short half unlabelled.
    ticks = np.unique([low, low / 2, 0.0, high / 2, high])
    bar.set_ticks(ticks)
    bar.set_ticklabels([f"{t:.2g}" for t in ticks])


def _DrawVia(ax, via_points: np.ndarray | None, axes: tuple[int, int]) -> None:
    if via_points is not None and len(via_points):
        via = np.asarray(via_points, dtype=float)
        via = via.reshape(-1, via.shape[-1])[:, list(axes)]
        ax.plot(via[:, 0], via[:, 1], "s", mfc="none", mec="k", ms=7, label="via points")


#: The three projections of a 3-D map: (shown axes, the axis minimized over, title).
PROJECTIONS = (((0, 1), 2, "x-y (most negative over z)"), ((0, 2), 1, "x-z (over y)"),
               ((1, 2), 0, "y-z (over x)"))


def weight_change_projections_figure(incoming_mean: np.ndarray, dims: Sequence[int],
                                     obstacles: Sequence[Obstacle], title: str,
                                     via_points: np.ndarray | None = None,
                                     metres_per_unit: float = METRES_PER_UNIT):
    """A 3-D run's learned map seen along each axis: x-y, x-z and y-z panels, each pixel the
    most negative mean incoming change along the hidden axis; one colour scale.

    ``dims`` is the grid's (n, n, layers) (``StateGrid.dims``); pixels are centred on the
    neurons' preferred positions, the depth axis at the plane's spacing.
    """
    n, layers = int(dims[0]), int(dims[2])
    cube = np.asarray(incoming_mean, dtype=float).reshape(layers, n, n)  # (z, y, x)
    spacing = 2.0 / (n - 1)
    depth = 0.5 * (layers - 1) * spacing
    lower, upper = np.array([-1.0, -1.0, -depth]), np.array([1.0, 1.0, depth])
    # The cube's axes are (z, y, x): hiding workspace axis a minimizes over cube axis 2 - a,
    # and the two kept ones come out as (vertical, horizontal), as imshow wants them.
    fields = {hidden: cube.min(axis=2 - hidden) for _, hidden, _ in PROJECTIONS}
    low, high, cmap, norm = _ChangeScale(np.concatenate([f.ravel() for f in fields.values()]))
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.6), constrained_layout=True)
    names = "xyz"
    for ax, (shown, hidden, name) in zip(axes, PROJECTIONS):
        h, v = shown
        extent = (lower[h] - spacing / 2, upper[h] + spacing / 2,
                  lower[v] - spacing / 2, upper[v] + spacing / 2)
        image = ax.imshow(fields[hidden], origin="lower", extent=extent, cmap=cmap, norm=norm,
                          interpolation="nearest")
        for obstacle in obstacles:
            ax.add_patch(obstacle_patch(obstacle, shown, fill=False, color="k", lw=1.2))
        _DrawVia(ax, via_points, shown)
        scale = f"units, 1 unit = {metres_per_unit:.2f} m"
        ax.set_xlabel(f"{names[h]} ({scale})")
        ax.set_ylabel(f"{names[v]} ({scale})")
        ax.set_aspect("equal")
        ax.set_title(name)
    _ChangeBar(axes[-1], image, "mean incoming weight change (nats)", low, high)
    fig.suptitle(title)
    return fig


def plot_weight_change_projections(path: Path, incoming_mean: np.ndarray, dims: Sequence[int],
                                   obstacles: Sequence[Obstacle], title: str,
                                   via_points: np.ndarray | None = None,
                                   metres_per_unit: float = METRES_PER_UNIT) -> None:
    """``weight_change_projections_figure`` saved to ``path``."""
    fig = weight_change_projections_figure(incoming_mean, dims, obstacles, title, via_points,
                                           metres_per_unit)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _HalfMap(start: float, stop: float) -> ListedColormap:
    return ListedColormap(plt.get_cmap("RdBu_r")(np.linspace(start, stop, 128)))


def draw_plans(ax, paths: Sequence[np.ndarray]) -> None:
    """Paths per segment: the first EARLY_SEGMENTS blue, on top of the rest in orange
    (the paper's colours)."""
    for xy in paths[EARLY_SEGMENTS:]:
        ax.plot(xy[:, 0], xy[:, 1], color="tab:orange", lw=0.5, alpha=0.4)
    for xy in paths[:EARLY_SEGMENTS]:
        ax.plot(xy[:, 0], xy[:, 1], color="tab:blue", lw=1.0)


def plot_weight_change(path: Path, incoming_mean: np.ndarray, grid_size: int,
                       obstacles: Sequence[Obstacle], title: str,
                       via_points: np.ndarray | None = None,
                       metres_per_unit: float = METRES_PER_UNIT) -> None:
    """Map of the mean change of each neuron's incoming weights."""
    fig, ax = plt.subplots(figsize=(5.4, 4.6), constrained_layout=True)
    draw_weight_change(ax, incoming_mean, grid_size, obstacles, via_points=via_points,
                       metres_per_unit=metres_per_unit)
    ax.set_title(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_occupancy(path: Path, occupancy: dict[str, np.ndarray], via_points: np.ndarray,
                   obstacles: Sequence[Obstacle], title: str,
                   metres_per_unit: float = METRES_PER_UNIT) -> None:
    """The A* baseline's blocked cells, its contact points and the true obstacles."""
    fig, ax = plt.subplots(figsize=(5, 5), constrained_layout=True)
    ax.imshow(occupancy["blocked"], origin="lower", extent=(-1, 1, -1, 1), cmap="Greys",
              vmin=0, vmax=1.5, interpolation="nearest")
    draw_workspace(ax, via_points, obstacles, metres_per_unit)
    contacts = occupancy["contacts"]
    if contacts.size:
        draw_stops(ax, contacts)
        ax.plot([], [], "x", color="k", ms=5, label="contacts (count)")
    ax.plot([], [], "s", color="0.55", label="blocked cells")
    ax.legend(loc="lower center", fontsize=7, ncol=3)
    ax.set_title(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
