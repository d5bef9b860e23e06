"""What the board-wide horizon costs a 2-D plan: e4_limit's network, both horizon rules.

    PYTHONPATH=$PWD python docs/faults/plan_cost.py

Alternates the two networks in one process (a load change lands on both); each plan gets
weights changed by 1e-6 nats, so the lookahead's backward messages are computed every time
(the cost after a learning segment; with unchanged weights they are reused).
"""
import time
import numpy as np
from srnn_drake.backends.network_setup import make_network
from srnn_drake.scenario import load_scenario
nets = {}
for label, text in (("edge", "{planner: {horizon_rule: edge}}"), ("board", "{}")):
    s = load_scenario(scenario_name="e4_limit", scenario_text=text)
    srnn, w, _ = make_network(s)
    nets[label] = (srnn, np.array(w))
rng = np.random.default_rng(0)
times = {k: [] for k in nets}
for rep in range(60):
    for label, (srnn, w) in nets.items():
        t = time.perf_counter(); srnn.plan(w - 1e-6 * rep, np.array([-0.6, -0.6]), 1, rng); times[label].append(time.perf_counter() - t)
for k, v in times.items():
    print(k, nets[k][0].rules.horizon, f"median {1e3*np.median(v):.2f} ms")
print("ratio board/edge", np.median(times["board"]) / np.median(times["edge"]))
