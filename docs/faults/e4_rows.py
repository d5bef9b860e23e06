"""The e4 table of the runs a folder holds, whatever seeds each condition has:
python docs/faults/e4_rows.py RUNS CONDITION [CONDITION ...]

Reads the measurements ``srnn-drake experiment e4`` keeps beside each run folder
(``<condition>-seed<N>.e4.json``); prints, per condition, medians [IQR] of the e4 keys
over the seeds found, then one row per seed, and the repair bar's count.  (The
experiment's own ``e4.md`` tables one seed range for every condition it is given, and
runs what is missing.)
"""

import json
import sys
from pathlib import Path

from srnn_drake.study.e4 import KEYS, REPAIR_REACH_S, _value, after_fault_share
from srnn_drake.study.tables import median_iqr

folder = Path(sys.argv[1])
header = "| condition | seeds | " + " | ".join(KEYS) + " |"
rows, per_seed, repairs = [], [], []
for condition in sys.argv[2:]:
    got = {}
    for seed in range(100):
        measured = folder / f"{condition}-seed{seed}.e4.json"
        if measured.exists():
            row = json.loads(measured.read_text())
            row["inhibited_inside_share_after_fault"] = after_fault_share(
                folder / f"{condition}-seed{seed}", row)
            got[seed] = row
    if not got:
        continue
    seeds = ",".join(map(str, got))
    cells = [median_iqr([_value(r, k) for r in got.values()], 2) for k in KEYS]
    rows.append(f"| {condition} | {seeds} | " + " | ".join(cells) + " |")
    for seed, row in got.items():
        values = [_value(row, k) for k in KEYS]
        per_seed.append(f"| {condition} | {seed} | " + " | ".join(
            "–" if v is None else f"{v:.3g}" if isinstance(v, float) else str(v)
            for v in values) + " |")
    if "repair" in condition:
        reach = [row["repair_reach_s"] for row in got.values()]
        within = sum(r is not None and r <= REPAIR_REACH_S for r in reach)
        repairs.append(f"{condition}: the freed via point reached within {REPAIR_REACH_S:.0f} s "
                       f"of the repair in {within}/{len(reach)} seeds "
                       f"({', '.join('–' if r is None else f'{r:.1f}' for r in reach)} s)")
print(header)
print("|---|---|" + "---|" * len(KEYS))
print("\n".join(rows))
print()
print("| condition | seed | " + " | ".join(KEYS) + " |")
print("|---|---|" + "---|" * len(KEYS))
print("\n".join(per_seed))
print()
print("\n".join(repairs))
