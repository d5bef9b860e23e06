"""``srnn-drake sweep``: conditions x varied settings x seeds as independent runs (Dask by default).

Each run writes its normal run folder to ``DIR/runs/<label>/seed<N>`` (plus
``sweep_run.json``, which says how it was made); a failed run leaves
``DIR/runs/<label>/seed<N>.error.json`` instead and the sweep goes on.
Re-running a sweep skips every run whose folder is complete, so an
interrupted sweep resumes. ``results.csv`` and ``table.md`` are rebuilt
from the run folders on disk after every sweep (and by ``srnn-drake report``).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.files import atomic_write_text, portable_path
from srnn_drake.study import tables
from srnn_drake.study.engine import (Outcome, RunSpec, check_execution, execute, is_complete,
                                     run_specs)
from srnn_drake.study.evaluation import CONDITIONS, acceptance_metrics

#: Columns of ``table.md`` (derived acceptance metrics, then summary metrics).
TABLE_METRICS = (
    ("collisions", "colliding segments", 0),
    ("adaptation_time_s", "adaptation time (s)", 2),
    ("first_collision_time_s", "first collision (s)", 1),
    ("last_collision_time_s", "last collision (s)", 1),
    ("throughput_per_min", "via points / min", 1),
    ("planned_hits_after_adaptation", "planned hits after last collision", 0),
    ("realtime_factor", "real-time factor", 1),
)
#: Counts over the runs of a condition in ``table.md``.
TABLE_COUNTS = (("stopped_for_good", "collision-free last 300 s"), ("stuck", "stuck at the end"))
RUNS = "runs"
MANIFEST = "sweep.json"


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: a condition, one value per varied key, a seed."""

    condition: str
    varied: tuple[tuple[str, str], ...]
    seed: int

    @property
    def label(self) -> str:
        """The run's condition and varied values, e.g. ``full,learner.replays=5``."""
        return ",".join([self.condition] + [f"{k}={v}" for k, v in self.varied])

    def folder(self, out: Path) -> Path:
        return out / RUNS / self.label.replace("/", "_") / f"seed{self.seed}"

    def error_file(self, out: Path) -> Path:
        folder = self.folder(out)
        return folder.with_name(folder.name + ".error.json")

    def overrides(self) -> list[str]:
        """YAML override texts, applied in order on top of the scenario."""
        return [CONDITIONS[self.condition]] + [nested_override(k, v) for k, v in self.varied]


def nested_override(key: str, value: str) -> str:
    """``learner.replays``, ``5`` -> ``{learner: {replays: 5}}``."""
    parts = key.split(".")
    return "".join("{" + p + ": " for p in parts) + value + "}" * len(parts)


def check_key(key: str) -> None:
    """Raise ConfigError unless ``key`` is a dotted path to a scenario field."""
    from srnn_drake.scenario import Scenario

    schema, path = Scenario, []
    for part in key.split("."):
        if schema is None or not dataclasses.is_dataclass(schema):
            raise ConfigError(f"--vary key {key!r}: {'.'.join(path)} has no fields")
        names = [f.name for f in dataclasses.fields(schema)]
        if part not in names:
            where = ".".join(path) or "the scenario"
            raise ConfigError(f"--vary key {key!r}: {where} has no field {part!r}; "
                              f"choose from {', '.join(names)}")
        field_type = {f.name: f.type for f in dataclasses.fields(schema)}[part]
        schema = field_type if dataclasses.is_dataclass(field_type) else None
        path.append(part)
    if schema is not None:
        raise ConfigError(f"--vary key {key!r} names a whole section; vary one of its fields")


def parse_vary(items: Sequence[str]) -> list[tuple[str, list[str]]]:
    """``["learner.replays=1,5,20"]`` -> ``[("learner.replays", ["1", "5", "20"])]``."""
    parsed = []
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        choices = [v.strip() for v in values.split(",")] if sep else []
        if not key or not choices or not all(choices):
            raise ConfigError(f"--vary must look like KEY=V1,V2,..., got {item!r}")
        check_key(key)
        if key in (k for k, _ in parsed):
            raise ConfigError(f"--vary key {key!r} is given twice")
        parsed.append((key, choices))
    return parsed


def expand(conditions: Sequence[str], vary: Sequence[tuple[str, list[str]]],
           seeds: Sequence[int]) -> list[SweepRun]:
    """The cross product conditions x values of every varied key x seeds."""
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        raise ConfigError(f"unknown condition(s) {unknown}; choose from {list(CONDITIONS)}")
    keys = [k for k, _ in vary]
    combos = list(itertools.product(*(values for _, values in vary)))  # [()] if none
    return [SweepRun(condition, tuple(zip(keys, combo)), seed)
            for condition in conditions for combo in combos for seed in seeds]


@dataclass
class SweepSettings:
    """What every run of a sweep shares."""

    scenario: str
    scenario_file: str | None
    backend: str
    duration: float | None
    model_from: str | None

    def command(self, runs: Sequence[SweepRun], out: Path, vary) -> str:
        """The command line that (re)creates this sweep."""
        conditions = list(dict.fromkeys(r.condition for r in runs))
        seeds = sorted({r.seed for r in runs})
        words = ["srnn-drake sweep", f"--scenario {self.scenario}"]
        if self.scenario_file:
            words.append(f"--scenario-file {portable_path(self.scenario_file)}")
        words += [f"--seeds {tables.format_seeds(seeds)}",
                  f"--conditions {','.join(conditions)}"]
        words += [f"--vary {k}={','.join(v)}" for k, v in vary]
        words.append(f"--backend {self.backend}")
        if self.duration is not None:
            words.append(f"--duration {self.duration:g}")
        if self.model_from:
            words.append(f"--model-from {portable_path(self.model_from)}")
        words.append(f"--out {portable_path(out)}")
        return " ".join(words)


def run_spec(run: SweepRun, settings: SweepSettings, out: Path) -> RunSpec:
    """The engine's spec of one sweep entry: its folder, its record, its source model."""
    model = source_model(run, Path(settings.model_from)) if settings.model_from else None
    record = {"condition": run.condition, "varied": dict(run.varied), "seed": run.seed,
              "label": run.label, "backend": settings.backend, "scenario": settings.scenario}
    return RunSpec(scenario=settings.scenario, scenario_file=settings.scenario_file,
                   overrides=tuple(run.overrides()), backend=settings.backend, seed=run.seed,
                   duration=settings.duration, model=None if model is None else str(model),
                   out=str(run.folder(out)), label=run.label,
                   extra_files={"sweep_run.json": json.dumps(record, indent=2) + "\n"})


def _status(outcome: Outcome) -> dict:
    status = {"label": outcome.spec.label, "seed": outcome.spec.seed, "status": outcome.status}
    if outcome.error is not None:
        status["error"] = outcome.error
    return status


def run_one(run: SweepRun, settings: SweepSettings, out: str) -> dict:
    """Run one sweep entry and write its folder; never raises (errors are recorded)."""
    return _status(execute(run_spec(run, settings, Path(out))))


def source_model(run: SweepRun, model_from: Path) -> Path | None:
    """What a run starts from: the same run's model in an earlier sweep.

    The network's ``model.npz``, or the A* baseline's ``occupancy.npz``.
    """
    folder = run.folder(model_from)
    if not is_complete(folder):
        raise ConfigError(f"--model-from: no complete run {folder}")
    for name in ("model.npz", "occupancy.npz"):
        if (folder / name).exists():
            return folder / name
    return None


def run_sweep(runs: Sequence[SweepRun], settings: SweepSettings, out: Path, *,
              scheduler: str | None = None, workers: int = 2, execution: str = "dask",
              progress: Callable[[int, int], None] | None = None,
              desc: str | None = None) -> list[dict]:
    """Run every run not yet complete under ``out``; returns the statuses of those run."""
    specs = [run_spec(run, settings, out) for run in runs]
    outcomes = run_specs(specs, execution=execution, workers=workers, scheduler=scheduler,
                         resume=True, progress=progress, desc=desc)
    return [_status(o) for o in outcomes if o.status != "skipped"]


def flatten(value, prefix: str = "") -> dict:
    """Nested dicts and lists of a summary as dotted scalar columns."""
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        items = ((str(i), v) for i, v in enumerate(value))
    else:
        return {prefix: json.dumps(value) if isinstance(value, list) else value}
    flat = {}
    for key, item in items:
        flat.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
    return flat


def collect(out: Path) -> list[dict]:
    """One row per run found under ``out/runs``: identity, status, every metric."""
    rows = []
    base = out / RUNS
    if not base.is_dir():
        return rows
    for meta_file in sorted(base.glob("*/seed*/sweep_run.json")):
        folder = meta_file.parent
        meta = json.loads(meta_file.read_text())
        summary = json.loads((folder / "summary.json").read_text())
        row = {"label": meta["label"], "condition": meta["condition"], "seed": meta["seed"],
               **{f"vary.{k}": v for k, v in meta["varied"].items()},
               "status": "ok" if summary.get("complete", True) else "interrupted",
               "error": "", "folder": str(folder.relative_to(out))}
        row.update(acceptance_metrics(summary))
        row.update({k: v for k, v in flatten(summary).items() if k not in row})
        if row.get("realtime_factor") is None and summary["wall_time_s"] > 0:
            row["realtime_factor"] = summary["sim_time_s"] / summary["wall_time_s"]
        rows.append(row)
    for error_file in sorted(base.glob("*/seed*.error.json")):
        if is_complete(error_file.with_name(error_file.name[:-len(".error.json")])):
            continue
        error = json.loads(error_file.read_text())
        condition = error["label"].split(",")[0]
        rows.append({"label": error["label"], "condition": condition, "seed": error["seed"],
                     "status": "failed", "error": error["error"],
                     "folder": str(error_file.relative_to(out))})
    rows.sort(key=lambda r: (r["label"], r["seed"]))
    return rows


#: Conditions come first in this order in tables and figures; others follow by name.
CONDITION_ORDER = ("full", "no_learning", "astar", "paper", "no_replay", "constant_lr",
                   "no_rejection", "grid30")


def group_rows(rows: Sequence[dict]) -> dict[str, list[dict]]:
    """Rows by label, the labels in CONDITION_ORDER of their condition."""
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(row["label"], []).append(row)
    rank = {c: i for i, c in enumerate(CONDITION_ORDER)}

    def key(label: str):
        condition = groups[label][0]["condition"]
        return rank.get(condition, len(rank)), condition, label

    return {label: groups[label] for label in sorted(groups, key=key)}


def markdown_table(rows: Sequence[dict]) -> str:
    """Median [IQR] per condition of the headline metrics, plus counts."""
    header = (["condition", "runs ok / failed"] + [t for _, t in TABLE_COUNTS]
              + [t for _, t, _ in TABLE_METRICS])
    lines = []
    for label, group in group_rows(rows).items():
        ok = [r for r in group if r["status"] == "ok"]
        cells = [label, f"{len(ok)} / {len(group) - len(ok)}"]
        cells += [tables.count([r[key] for r in ok]) for key, _ in TABLE_COUNTS]
        # Times about collisions only exist for runs that collided.
        cells += [tables.median_iqr((r.get(key) for r in ok), digits)
                  for key, _, digits in TABLE_METRICS]
        lines.append(cells)
    return tables.markdown_table(header, lines)


def manifest_commands(manifest: dict) -> list[str]:
    """Every command that added runs to a sweep folder, oldest first."""
    return manifest.get("commands") or ([manifest["command"]] if "command" in manifest else [])


def write_results(out: Path) -> list[dict]:
    """Rebuild ``results.csv`` and ``table.md`` from the run folders under ``out``."""
    rows = collect(out)
    tables.write_csv(out / "results.csv", rows)
    manifest = read_manifest(out)
    commands = "".join(f"    {c}\n" for c in manifest_commands(manifest))
    text = (f"# Sweep {out.name}\n\nScenario `{manifest.get('scenario', '?')}`, backend "
            f"`{manifest.get('backend', '?')}`. Cells are median [first quartile, third "
            "quartile] over the runs of a condition (times about collisions over the runs "
            "that collided). Regenerate with:\n\n"
            f"{commands}\n{markdown_table(rows)}\n")
    atomic_write_text(out / "table.md", text)
    return rows


def read_manifest(out: Path) -> dict:
    try:
        return json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError):
        return {}


def write_manifest(out: Path, settings: SweepSettings, command: str) -> None:
    """Record the sweep's settings; a folder holds one scenario/backend/duration only."""
    previous = read_manifest(out)
    mine = dataclasses.asdict(settings)
    clash = {k: (previous[k], v) for k, v in mine.items() if k in previous and previous[k] != v}
    if clash:
        details = "; ".join(f"{k}: {a!r} there, {b!r} now" for k, (a, b) in clash.items())
        raise ConfigError(f"--out {out} holds another sweep ({details}); use another --out")
    commands = manifest_commands(previous)
    if command not in commands:
        commands.append(command)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / MANIFEST, json.dumps({**mine, "commands": commands}, indent=2)
                      + "\n")


def sweep_command(*, settings: SweepSettings, conditions: Sequence[str], vary_items: Sequence[str],
                  seeds: Sequence[int], out: Path, scheduler: str | None, workers: int,
                  execution: str = "dask") -> int:
    """The CLI entry: check everything, run what is missing, aggregate, print the table."""
    from srnn_drake.scenario import apply_overrides, load_scenario

    check_execution(execution, workers, scheduler)
    vary = parse_vary(vary_items)
    runs = expand(conditions, vary, seeds)
    # Fail now, on one line, for a bad scenario, condition or value, not in every worker.
    base = load_scenario(filename=settings.scenario_file, scenario_name=settings.scenario)
    for run in {r.label: r for r in runs}.values():
        apply_overrides(base, run.overrides()).validate()
    if settings.model_from:
        for run in runs:
            source_model(run, Path(settings.model_from))
    command = settings.command(runs, out, vary)
    write_manifest(out, settings, command)
    statuses = run_sweep(runs, settings, out, scheduler=scheduler, workers=workers,
                         execution=execution, desc="sweep")
    rows = write_results(out)
    print(markdown_table(rows))
    failed = [s for s in statuses if s["status"] != "ok"]
    for status in failed:
        print(f"srnn-drake: run {status['label']} seed {status['seed']} failed: "
              f"{status['error']}", file=sys.stderr)
    print(out / "table.md")
    return 1 if failed else 0
