"""Every 2-D default run stays bit-identical through the N-dimensional change (issue 25).

The digests were computed on main before the change (commit e315370) from
short kinematic runs: each segment's plan, executed path, dissonance, stop
and reached rows, and the final weights. A change that moves any float of a
2-D run changes its digest.

numpy picks its exp/log kernels by the CPU: on a machine with AVX-512 they
round differently in the last bit from the AVX2 ones the digests were made
with, and a stochastic run then draws other samples (measured: main and
e315370 agree with each other on such a machine and both differ from the
pins). So the runs go in a child interpreter with numpy's AVX-512 dispatch
turned off (``NPY_DISABLE_CPU_FEATURES``), which reproduces the pins there.
"""

import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.core.weights import BandedWeights
from srnn_drake.scenario import load_scenario

# name: (scenario, overrides, duration s, digest on main e315370)
CASES = {
    "e1_lookahead": ("e1", "{}", 40.0, "26471e6429aa1120ee0334a0934214bc"),
    "e1_forward": ("e1", "{planner: {method: forward}}", 40.0,
                   "2febfefdd1769e15b4116b512ed964ab"),
    "e1_banded20": ("e1", "{network: {grid_size: 20}}", 24.0,
                    "059e551c672252aaf81762f522ae776e"),
    "e1_astar": ("e1", "{method: astar}", 40.0, "b7a5d9f7f04b6dd1178d4ce852dd141e"),
    "e2_lookahead": ("e2", "{}", 24.0, "7944f5445f80b87eee9f327b73e6f0dd"),
}


def digest(result) -> str:
    """sha256 (first 32 hex digits) of every record's arrays and events and the weights."""
    h = hashlib.sha256()
    for r in result.records:
        for a in (r.plan, r.executed, r.alpha):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(repr((r.stop_step, r.stop_time, r.collided_obstacle, r.reached_rows,
                       r.skipped_rows)).encode())
    w = result.weights
    if w is not None:
        if isinstance(w, BandedWeights):
            w = w.dense()
        h.update(np.ascontiguousarray(w).tobytes())
    return h.hexdigest()[:32]


# numpy's feature groups above AVX2 (naming one the CPU lacks is allowed)
AVX2_ONLY = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}


def run_case(name: str) -> dict:
    """One case's digest and collision count, in this interpreter."""
    scenario_name, text, duration, _ = CASES[name]
    scenario = load_scenario(scenario_name=scenario_name, scenario_text=text)
    scenario.simulation_duration = duration
    result = run_kinematic(scenario)
    return {"digest": digest(result), "collisions": result.summary["collisions"]}


@pytest.fixture(scope="module")
def measured() -> dict:
    """Every case run once in a child interpreter on the AVX2 kernels."""
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); "
            "import test_two_d_unchanged as t; "
            "print(json.dumps({n: t.run_case(n) for n in t.CASES}))")
    done = subprocess.run([sys.executable, "-c", code, os.path.dirname(__file__)],
                          env={**os.environ, **AVX2_ONLY}, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize("name", list(CASES))
def test_two_d_run_is_bit_identical_to_main(name, measured):
    if name == "e1_lookahead":
        assert measured[name]["collisions"] >= 1  # the run learns something
    assert measured[name]["digest"] == CASES[name][3]
