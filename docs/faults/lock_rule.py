import numpy as np
from srnn_drake.core.timeline import JointFault
from srnn_drake.station.reachability import fault_map
from srnn_drake.station.station import StationConfig, MakeIk
cfg = StationConfig(); qn = MakeIk(cfg).q_nominal
VIA = np.array([[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]])
for j in range(1, 7):
    m = fault_map(cfg, JointFault(f"joint_{j}", "lock"), lock_value=qn[j-1], n=21)
    print(f"joint_{j} lock {qn[j-1]:.3f}: unreachable {1-m.reachable.mean():.3f} untracked {1-m.tracked.mean():.3f} vias reachable {m.reachable_at(VIA).tolist()}")
