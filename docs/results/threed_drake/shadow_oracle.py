"""The Drake station's ceiling in 3-D: the full grid given the arm's true map, learning off.

    PYTHONPATH=$PWD python docs/results/threed_drake/shadow_oracle.py SCENARIO FIRST-LAST \
        INFLATE [OUT.json]

The kinematic ceiling (docs/results/threed_box/oracle_3d.py) vetoes the neurons whose tool
position is near an obstacle. On the Drake station the whole arm is watched, so a tool
position is blocked also when, in the pose the station's IK gives for it, any other arm
geometry is near an obstacle (the obstacle's "shadow"). This script computes that map: for
every neuron, the station's ToolIk pose (solved from the nearest solved neuron, as the tracker
solves from its last reference) and the smallest signed distance from any arm or tool geometry
to any obstacle of the scenario (every obstacle of the timeline, SceneGraph's own query); the
neuron is vetoed (incoming weights lowered by 10 nats) when that distance is below the safety
stop's margin + INFLATE grid spacings, or when the kinematic ceiling vetoes it. Then the
scenario runs on the Drake station with learning disabled. What this map cannot do, no
learned inhibition can. Prints the map's composition, one JSON row per seed and the medians.
"""

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.systems.framework import DiagramBuilder

from srnn_drake.backends.network_setup import make_network
from srnn_drake.scenario import load_scenario
from srnn_drake.station.obstacles import ObstacleGeometry
from srnn_drake.station.station import AddLwr, MakeIk
from srnn_drake.study.oracle import learning_off_rows, obstacle_map, summary_line, vetoed_model


class ArmObstacleDistance:
    """Smallest signed distance (m) from the arm and tool to the obstacles, at a pose."""

    def __init__(self, config, obstacles, max_distance: float) -> None:
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        AddLwr(plant, config)
        self._obstacles = set()
        for i, obstacle in enumerate(obstacles):
            pose, shape = ObstacleGeometry(config, obstacle)
            self._obstacles.add(plant.RegisterCollisionGeometry(
                plant.world_body(), pose, shape, f"obstacle_{i}", CoulombFriction()))
        plant.Finalize()
        self._diagram = builder.Build()
        context = self._diagram.CreateDefaultContext()
        self._plant, self._context = plant, plant.GetMyContextFromRoot(context)
        self._query_port = scene_graph.get_query_output_port()
        self._sg_context = scene_graph.GetMyContextFromRoot(context)
        self._max = max_distance

    def __call__(self, q: np.ndarray) -> float:
        self._plant.SetPositions(self._context, q)
        query = self._query_port.Eval(self._sg_context)
        best = self._max
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=self._max):
            if (pair.id_A in self._obstacles) != (pair.id_B in self._obstacles):
                best = min(best, pair.distance)
        return best


def arm_poses(config, positions: np.ndarray) -> np.ndarray:
    """The station's IK pose of every normalized position, each solved from the nearest
    position solved before it (positions taken in order of distance from the centre)."""
    ik = MakeIk(config)
    ws = config.workspace
    order = np.argsort(np.linalg.norm(positions, axis=1))
    poses = np.zeros((len(positions), len(ik.q_nominal)))
    done: list[int] = []
    for k in order:
        seed = ik.q_nominal
        if done:
            near = min(done, key=lambda d: np.linalg.norm(positions[d] - positions[k]))
            seed = poses[near]
        poses[k] = ik.solve(ws.to_world(positions[k]), seed, max_iterations=300).q
        done.append(k)
    return poses


def shadow_model(name: str, inflate: float, folder: Path) -> tuple[Path, dict]:
    """The prior with the arm's (widened) blocked tool positions vetoed, and the map's counts."""
    scenario = load_scenario(scenario_name=name)
    config = scenario.station_config()
    srnn, weights, _ = make_network(scenario)
    positions = srnn.grid.positions
    obstacles = scenario.timeline().every_obstacle()
    tool = obstacle_map(scenario, srnn, inflate)
    widen = config.safety.margin + config.workspace.to_metres(inflate * srnn.grid.spacing)
    distance = ArmObstacleDistance(config, obstacles, max_distance=widen + 0.05)
    arm = np.array([distance(q) <= widen for q in arm_poses(config, positions)])
    blocked = tool | arm
    counts = {"neurons": int(srnn.grid.size), "tool_map": int(tool.sum()),
              "arm_map": int(arm.sum()), "arm_only": int((arm & ~tool).sum()),
              "vetoed": int(blocked.sum())}
    model = vetoed_model(folder / "shadow_oracle.npz", scenario, srnn, weights, blocked)
    return model, counts


def main() -> None:
    name, seeds, inflate = sys.argv[1], sys.argv[2], float(sys.argv[3])
    out = Path(sys.argv[4]) if len(sys.argv) > 4 else None
    first, last = (int(v) for v in seeds.split("-"))
    model, counts = shadow_model(name, inflate, Path(tempfile.mkdtemp(prefix="shadow_")))
    print(json.dumps({"scenario": name, "inflate": inflate, **counts}), flush=True)
    rows = learning_off_rows(name, range(first, last + 1), model, backend="drake")
    if out is not None:
        out.write_text(json.dumps({"map": counts, "rows": rows}, default=float, indent=1))
    print(summary_line(f"{name} drake arm map inflate {inflate:g}", rows))


if __name__ == "__main__":
    main()
