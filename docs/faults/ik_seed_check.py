import numpy as np
from srnn_drake.station.station import StationConfig, MakeIk
from srnn_drake.station.ik import TRACKING_TOLERANCES
cfg = StationConfig(); ik = MakeIk(cfg); ws = cfg.workspace
rng = np.random.default_rng(0); diffs = []
for x0 in np.linspace(-0.5, 0.4, 10):
    start = ik.solve(ws.to_world([x0, -0.6]), ik.q_nominal, max_iterations=300).q
    target = ws.to_world([x0 + 0.02, -0.6])
    a = ik.solve(target, start, **TRACKING_TOLERANCES).q
    measured = start.copy(); measured[3] = min(measured[3], 1.92); measured += rng.normal(0, 0.02, 7) * (np.arange(7) != 3)
    b = ik.solve(target, measured, **TRACKING_TOLERANCES).q
    diffs.append(np.abs(a - b).max()); print(round(abs(a[3]-b[3]),6), end=" ")
print("max |q(seed reference) - q(seed measured)| over 10 targets (rad):", np.round(diffs, 5), "max", max(diffs))
