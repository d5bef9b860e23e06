"""Paper-style figures of a run: paths, dissonance over time, weight-change map."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from srnn_drake.core.geometry import Obstacle  # noqa: E402
from srnn_drake.core.metrics import SegmentRecord  # noqa: E402

EARLY_SEGMENTS = 15


def draw_workspace(ax, via_points: np.ndarray, obstacles: Sequence[Obstacle]) -> None:
    for obstacle in obstacles:
        ax.add_patch(plt.Circle(obstacle.center, obstacle.radius, color="tab:red", alpha=0.5))
    loop = np.vstack([via_points, via_points[:1]])
    ax.plot(loop[:, 0], loop[:, 1], ":", color="0.6", lw=0.8)
    ax.plot(via_points[:, 0], via_points[:, 1], "s", color="k", ms=6, label="via points")
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_aspect("equal")


def plot_paths(path: Path, records: Sequence[SegmentRecord], via_points: np.ndarray,
               obstacles: Sequence[Obstacle], title: str) -> None:
    """Mental (left) and executed (right) paths; first segments blue, the rest orange."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 5), constrained_layout=True)
    for ax, key, name in ((axes[0], "plan", "mental plans"), (axes[1], "executed", "executed")):
        draw_workspace(ax, via_points, obstacles)
        draw_plans(ax, [getattr(record, key) for record in records])
        stops = np.array([r.executed[r.stop_step] for r in records if r.stop_step is not None])
        if key == "executed" and stops.size:
            ax.plot(stops[:, 0], stops[:, 1], "x", color="k", ms=5, label="safety stops")
        ax.plot([], [], color="tab:blue", label=f"segments 1-{EARLY_SEGMENTS}")
        ax.plot([], [], color="tab:orange", label="later segments")
        ax.set_title(name)
        ax.legend(loc="lower center", fontsize=7, ncol=2)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_dissonance(path: Path, records: Sequence[SegmentRecord], threshold: float,
                    step_duration: float, title: str) -> None:
    """Cognitive dissonance of every step over time, with the learning threshold."""
    fig, ax = plt.subplots(figsize=(9, 3.2), constrained_layout=True)
    if records:
        times = np.concatenate([r.start_time + step_duration * np.arange(1, r.alpha.size + 1)
                                for r in records])
        alpha = np.concatenate([r.alpha for r in records])
        ax.plot(times, alpha, color="tab:blue", lw=0.8, label="dissonance (gated)")
        collided = [r.stop_time for r in records if r.stop_time is not None]
        ax.plot(collided, np.zeros(len(collided)), "|", color="tab:red", ms=10,
                label="safety stops")
    ax.axhline(threshold, color="k", ls="--", lw=0.8, label=f"threshold {threshold}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("alpha_t")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper right")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_weight_change(ax, incoming_mean: np.ndarray, grid_size: int,
                       obstacles: Sequence[Obstacle],
                       label: str = "mean incoming weight change") -> None:
    """The per-neuron mean incoming-weight change as a map, obstacles outlined."""
    field = incoming_mean.reshape(grid_size, grid_size)
    bound = max(float(np.abs(field).max()), 1e-12)
    image = ax.imshow(field, origin="lower", extent=(-1, 1, -1, 1), cmap="RdBu_r",
                      vmin=-bound, vmax=bound, interpolation="nearest")
    for obstacle in obstacles:
        ax.add_patch(plt.Circle(obstacle.center, obstacle.radius, fill=False,
                                color="k", lw=1.2))
    ax.figure.colorbar(image, ax=ax, label=label)


def draw_plans(ax, paths: Sequence[np.ndarray]) -> None:
    """Paths per segment: the first EARLY_SEGMENTS blue, on top of the rest in orange
    (the paper's colours)."""
    for xy in paths[EARLY_SEGMENTS:]:
        ax.plot(xy[:, 0], xy[:, 1], color="tab:orange", lw=0.5, alpha=0.4)
    for xy in paths[:EARLY_SEGMENTS]:
        ax.plot(xy[:, 0], xy[:, 1], color="tab:blue", lw=1.0)


def plot_weight_change(path: Path, incoming_mean: np.ndarray, grid_size: int,
                       obstacles: Sequence[Obstacle], title: str) -> None:
    """Map of the mean change of each neuron's incoming weights."""
    fig, ax = plt.subplots(figsize=(5, 4.4), constrained_layout=True)
    draw_weight_change(ax, incoming_mean, grid_size, obstacles)
    ax.set_title(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_occupancy(path: Path, occupancy: dict[str, np.ndarray], via_points: np.ndarray,
                   obstacles: Sequence[Obstacle], title: str) -> None:
    """The A* baseline's blocked cells, its contact points and the true obstacles."""
    fig, ax = plt.subplots(figsize=(5, 5), constrained_layout=True)
    ax.imshow(occupancy["blocked"], origin="lower", extent=(-1, 1, -1, 1), cmap="Greys",
              vmin=0, vmax=1.5, interpolation="nearest")
    draw_workspace(ax, via_points, obstacles)
    contacts = occupancy["contacts"]
    if contacts.size:
        ax.plot(contacts[:, 0], contacts[:, 1], "x", color="k", ms=5, label="contacts")
    ax.plot([], [], "s", color="0.55", label="blocked cells")
    ax.legend(loc="lower center", fontsize=7, ncol=3)
    ax.set_title(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
