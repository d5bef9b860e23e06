"""Build the online loop from a scenario, simulate it with one AdvanceTo, plot and summarize.

    python examples/online_loop.py --duration 60 --plot online_loop.png [--html replay.html]
"""
import argparse
import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from pydrake.systems.analysis import Simulator

from srnn_drake import BuildOnlineLoop, load_scenario
from srnn_drake.core.errors import ConfigError
from srnn_drake.figures import draw_plans, draw_workspace
from srnn_drake.station.harness import StartMeshcat
from srnn_drake.station.replay import OpenControls

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds of E1")
parser.add_argument("--plot", default=None,
                    help="the figure to write (default: none, nothing is left behind)")
parser.add_argument("--html", help="record a Meshcat replay into this file")
args = parser.parse_args()
try:
    scenario = load_scenario(scenario_name="e1")
    scenario.simulation_duration = args.duration
    scenario.validate()
    # Localhost only; needs DRAKE_ALLOW_NETWORK unset or containing "meshcat".
    meshcat = StartMeshcat() if args.html else None
except ConfigError as error:
    parser.error(str(error))  # one line, exit code 2

loop = BuildOnlineLoop(scenario, meshcat)
if meshcat is not None:
    loop.visualizer.StartRecording(set_transforms_while_recording=False)
simulator = Simulator(loop.diagram)
simulator.AdvanceTo(scenario.simulation_duration)
simulator.AdvancePendingEvents()  # the learner's update of the segment ending now
context = simulator.get_context()

records = loop.records(context)
fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), constrained_layout=True)
for ax, key, title in zip(axes, ("plan", "executed"), ("mental plans", "executed paths")):
    draw_workspace(ax, np.asarray(scenario.via_points), scenario.obstacles)
    draw_plans(ax, [getattr(record, key) for record in records])
    ax.set_title(title)
alpha = np.concatenate([record.alpha for record in records])  # per plan step, in time order
axes[2].plot(scenario.planner.step_duration * np.arange(1, alpha.size + 1), alpha, lw=0.8)
axes[2].axhline(scenario.learner.threshold, color="k", ls="--", lw=0.8)
axes[2].set(xlabel="time (s)", ylabel="dissonance", title="dissonance and learning threshold")
if args.plot:
    fig.savefig(args.plot, dpi=100)
if meshcat is not None:
    loop.visualizer.PublishRecording()
    Path(args.html).write_text(OpenControls(meshcat.StaticHtml()))
print(json.dumps(loop.summary(context), indent=1, default=float))
