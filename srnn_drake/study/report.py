"""``srnn-drake report``: sweeps into one Markdown report with tables and figures.

For every sweep folder: the median [IQR] table per condition (and per
obstacle when there are several), box plots of adaptation time, collisions
and throughput, and learning curves (colliding segments over time). A
headline table puts the paper's numbers beside ours.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from srnn_drake.core.errors import ConfigError  # noqa: E402
from srnn_drake.core.files import atomic_write_text, portable_path  # noqa: E402
from srnn_drake.study.sweep import (  # noqa: E402
    group_rows, manifest_commands, markdown_table, read_manifest, write_results)
from srnn_drake.study.tables import markdown_table as markdown_table_of  # noqa: E402
from srnn_drake.study.tables import median_iqr  # noqa: E402

PAPER = ("Efficient Online Adaptation with Stochastic Recurrent Neural Networks "
         "(Humanoids 2017)")
#: What the paper reports, per scenario: (metric, the paper's value, our column).
PAPER_NUMBERS = {
    "e1": [
        ("colliding experiences before adaptation", "7-9", "collisions"),
        ("adaptation time after the first collision (s)", "4-5", "adaptation_time_s"),
        ("last segment whose plan hits the obstacle", "15",
         "last_planned_hit_segment"),
    ],
    "e2": [
        ("collisions with the obstacle learned in E1", "0 (avoided from the start)",
         "per_obstacle.0.collisions"),
        ("first collision with the new obstacle (s)", "about 20",
         "per_obstacle.1.first_collision_time_s"),
        ("adaptation time for the new obstacle (s)", "4-5", "per_obstacle.1.adaptation_time_s"),
    ],
}
#: Where our scenario differs from the paper's in a way that shows in the headline.
SCENARIO_NOTES = {
    "e2": ("Our E2 starts at the last via point of the loop, so the new obstacle is on the "
           "first leg and is met after about 1 s; the paper met its second obstacle after "
           "about 20 s. Each condition starts from its own E1 result (the network's weights, "
           "or the baseline's occupancy grid)."),
}
#: The conditions of the headline table, in this order, when a sweep has them.
HEADLINE = {"full": "full method", "no_learning": "no learning", "astar": "A* baseline",
            "paper": "paper-literal learner"}
BOX_METRICS = (("adaptation_time_s", "adaptation time (s)"),
               ("collisions", "colliding segments"),
               ("throughput_per_min", "via points / min"))


def _savefig(fig, path: Path) -> None:
    """Save a figure under a temporary name, then rename it (never half-written)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)


def _values(group: Sequence[dict], key: str) -> list[float]:
    return [float(r[key]) for r in group
            if r["status"] == "ok" and r.get(key) not in (None, "")]


def plot_boxes(rows: Sequence[dict], path: Path, title: str) -> None:
    """Box plots per condition of adaptation time, collisions and throughput."""
    groups = group_rows(rows)
    fig, axes = plt.subplots(1, len(BOX_METRICS), figsize=(4.2 * len(BOX_METRICS), 4),
                             constrained_layout=True)
    for ax, (key, name) in zip(axes, BOX_METRICS):
        labels = list(groups)
        data = [_values(groups[label], key) for label in labels]
        shown = [(label, d) for label, d in zip(labels, data) if d]
        if shown:
            ax.boxplot([d for _, d in shown], tick_labels=[label for label, _ in shown],
                       showfliers=True)
        ax.set_title(name)
        ax.tick_params(axis="x", rotation=40, labelsize=8)
        if key != "throughput_per_min":  # spans orders of magnitude; may be 0
            ax.set_yscale("symlog", linthresh=0.1 if key == "adaptation_time_s" else 1.0)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(title)
    _savefig(fig, path)


def collision_curve(folder: Path, times: np.ndarray) -> np.ndarray | None:
    """Colliding segments up to each time of ``times`` in one run (None without a log)."""
    try:
        with np.load(folder / "log.npz") as log:
            start, stop = log["start_time"], log["stop_step"]
    except (OSError, KeyError):
        return None
    collided = np.sort(start[stop >= 0])
    return np.searchsorted(collided, times, side="right").astype(float)


def plot_curves(out: Path, rows: Sequence[dict], path: Path, title: str,
                early: float = 60.0) -> None:
    """Median and IQR over seeds of cumulative colliding segments, whole run and early part."""
    groups = group_rows(rows)
    horizon = max((float(r["sim_time_s"]) for r in rows if r["status"] == "ok"), default=1.0)
    times = np.linspace(0.0, horizon, 801)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4), constrained_layout=True)
    window = times <= early
    early_top = 1.0
    for label, group in groups.items():
        curves = [collision_curve(out / r["folder"], times) for r in group if r["status"] == "ok"]
        curves = np.array([c for c in curves if c is not None])
        if not len(curves):
            continue
        q1, median, q3 = np.percentile(curves, [25, 50, 75], axis=0)
        early_top = max(early_top, float(q3[window].max()))
        for ax in axes:
            (line,) = ax.plot(times, median, label=f"{label} ({len(curves)})")
            ax.fill_between(times, q1, q3, color=line.get_color(), alpha=0.2)
    axes[0].set_yscale("symlog", linthresh=10.0)
    axes[1].set_xlim(0.0, min(early, horizon))
    axes[1].set_ylim(0.0, 1.05 * early_top)
    for ax in axes:
        ax.set_xlabel("time (s)")
        ax.set_ylabel("colliding segments so far")
        ax.grid(alpha=0.3)
    axes[1].set_title(f"first {min(early, horizon):g} s (linear)")
    axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(title + ": median and IQR over seeds")
    _savefig(fig, path)


def per_obstacle_table(rows: Sequence[dict]) -> str:
    """Median [IQR] of each obstacle's collisions, first collision and adaptation time."""
    count = max((int(k.split(".")[1]) + 1 for r in rows for k in r
                 if k.startswith("per_obstacle.") and k.endswith(".collisions")), default=0)
    header = ["condition"] + [f"obstacle {j}: {name}" for j in range(count)
                              for name in ("collisions", "first collision (s)",
                                           "adaptation (s)")]
    metrics = (("collisions", 0), ("first_collision_time_s", 1), ("adaptation_time_s", 2))
    return markdown_table_of(header, (
        [label] + [median_iqr(_values(group, f"per_obstacle.{j}.{key}"), digits)
                   for j in range(count) for key, digits in metrics]
        for label, group in group_rows(rows).items()))


def headline_table(sweeps: Sequence[tuple[Path, dict, list[dict]]]) -> str:
    """The paper's numbers beside our full method, no learning and the baseline."""
    lines = []
    for folder, manifest, rows in sweeps:
        scenario = manifest.get("scenario", "")
        numbers = PAPER_NUMBERS.get(scenario)
        if not numbers:
            continue
        groups = group_rows(rows)
        shown = [c for c in HEADLINE if c in groups]
        lines += [f"**{scenario}, {manifest.get('backend')} backend** (`{folder.name}`; "
                  "median [IQR] over seeds)", "",
                  "| metric | the paper | " + " | ".join(HEADLINE[c] for c in shown) + " |",
                  "|" + "---|" * (len(shown) + 2)]
        for name, paper, key in numbers:
            cells = [median_iqr(_values(groups[c], key),
                                0 if "collisions" in key or "segment" in key else 2)
                     for c in shown]
            lines.append(f"| {name} | {paper} | " + " | ".join(cells) + " |")
        throughput = [median_iqr(_values(groups[c], "throughput_per_min"), 1) for c in shown]
        lines.append("| via points per minute | – | " + " | ".join(throughput) + " |")
        for key, name, paper in (("stopped_for_good", "runs collision-free in the last 300 s",
                                  "yes (its one run)"),
                                 ("stuck", "runs stuck at the end (no via point in 60 s)",
                                  "no (its one run)")):
            counts = [f"{sum(bool(r[key]) for r in groups[c] if r['status'] == 'ok')}"
                      f"/{len(_values(groups[c], 'collisions'))}" for c in shown]
            lines.append(f"| {name} | {paper} | " + " | ".join(counts) + " |")
        lines.append("")
        if scenario in SCENARIO_NOTES:
            lines += [SCENARIO_NOTES[scenario], ""]
    return "\n".join(lines)


def lifelong_section(path: Path) -> list[str]:
    """The report's lifelong part from an ``experiment lifelong`` CSV: bars, then medians."""
    from srnn_drake.study.lifelong import (EXTRA_BAR, FLOOR_BAR, LATE_BAR, RATIO_BAR, bars,
                                           parse_row, read_rows, table)

    rows = [parse_row(r) for r in read_rows(path)]
    if not rows:
        raise ConfigError(f"--lifelong {path}: no such study CSV, or it has no rows "
                          "(make one with srnn-drake experiment lifelong)")
    seeds = sorted({int(r["seed"]) for r in rows})
    return ["## Lifelong learning: crowded, held-out and E3 layouts beside the A* baseline", "",
            f"Kinematic backend, seeds {seeds[0]}-{seeds[-1]}, from `{portable_path(path)}` "
            "(`srnn-drake experiment lifelong`; every condition and layout in docs/learning.md "
            "section 6). LAYOUT vs astar: median throughput × the baseline's, median colliding "
            "segments − the baseline's, median collisions per 100 s after 60 s, stuck runs; "
            f"✓ when all hold (≥ {RATIO_BAR:g}, lowest run ≥ {FLOOR_BAR:g}, "
            f"≤ +{EXTRA_BAR:g}, ≤ {LATE_BAR:g}, 0).", "", bars(rows), "",
            "Median [IQR] per layout and condition:", "", table(rows), ""]


def e3_section(path: Path) -> list[str]:
    """An ``experiment e3`` result, its headings moved one level down."""
    if not path.is_file():
        raise ConfigError(f"--e3 {path}: no such file (make it with srnn-drake experiment e3)")
    lines = path.read_text().splitlines()
    return [("#" + line) if line.startswith("#") else line for line in lines] + [""]


def report_command(sweeps: Sequence[Path], out: Path | None, title: str, *,
                   lifelong: Path | None = None, e3: Path | None = None) -> int:
    """Write ``report.md`` and its figures for the given sweep folders (and, optionally,
    a lifelong study's CSV and an E3 result)."""
    for folder in sweeps:
        if not (folder / "sweep.json").exists():
            raise ConfigError(f"{folder} is not a sweep folder (no sweep.json); "
                              "make one with srnn-drake sweep")
    extra = (([lifelong_section(lifelong)] if lifelong else [])
             + ([e3_section(e3)] if e3 else []))
    out = out or sweeps[0]
    (out / "figures").mkdir(parents=True, exist_ok=True)
    loaded = []
    for folder in sweeps:
        rows = write_results(folder)
        if not rows:
            raise ConfigError(f"sweep {folder} has no runs yet")
        loaded.append((folder, read_manifest(folder), rows))
    words = (["srnn-drake", "report", *map(portable_path, sweeps), "--out", portable_path(out)]
             + (["--lifelong", portable_path(lifelong)] if lifelong else [])
             + (["--e3", portable_path(e3)] if e3 else []))
    command = " ".join(words)
    parts = [f"# {title}", "",
             "Every number below was measured by the sweeps listed with each section; the "
             "paper's numbers are from " + PAPER + ". Regenerate the runs with the sweep "
             "commands and this report with:", "", f"    {command}", ""]
    if loaded:
        parts += ["## Headline: the paper beside our runs", "", headline_table(loaded)]
    for folder, manifest, rows in loaded:
        name = folder.name
        label = f"{manifest.get('scenario')}, {manifest.get('backend')} backend"
        plot_boxes(rows, out / "figures" / f"{name}_boxes.png", label)
        plot_curves(folder, rows, out / "figures" / f"{name}_curves.png", label)
        notes = folder / "NOTES.md"
        parts += [f"## {label} (`{name}`)", ""]
        if notes.exists():  # what the runs' numbers alone do not say
            parts += [notes.read_text().strip(), ""]
        parts += ["Made with:", "",
                  *(f"    {c}" for c in manifest_commands(manifest)), "",
                  "Median [first quartile, third quartile] over the runs of each condition; "
                  "times about collisions are over the runs that collided.", "",
                  markdown_table(rows), ""]
        if any(k.startswith("per_obstacle.1.") for r in rows for k in r):
            parts += ["Per obstacle:", "", per_obstacle_table(rows), ""]
        parts += [f"![box plots](figures/{name}_boxes.png)", "",
                  f"![learning curves](figures/{name}_curves.png)", ""]
        failed = [r for r in rows if r["status"] != "ok"]
        if failed:
            parts += ["Failed runs:", ""] + [f"- {r['label']} seed {r['seed']}: {r['error']}"
                                             for r in failed] + [""]
    for section in extra:
        parts += section
    atomic_write_text(out / "report.md", "\n".join(parts))
    print(out / "report.md")
    return 0
