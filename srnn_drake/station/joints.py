"""The arm model's joints and their limits, read from the URDF (no pydrake needed).

Scenario validation uses these to check joint-fault events before any Diagram
is built; ``tests/station/test_joint_faults.py`` checks them against the plant.
"""

import functools
import xml.etree.ElementTree as ET

from srnn_drake.packaged import packaged_folder

#: The arm model, inside the installed package (models/lwr/lwr4plus.urdf).
LWR_URDF = ("lwr", "lwr4plus.urdf")


@functools.lru_cache(maxsize=1)
def _limits() -> tuple[tuple[str, float, float], ...]:
    root = ET.parse(packaged_folder("models").joinpath(*LWR_URDF)).getroot()
    rows = []
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "revolute" and limit is not None:
            rows.append((joint.get("name"), float(limit.get("lower")),
                         float(limit.get("upper"))))
    return tuple(rows)


def lwr_joint_limits() -> dict[str, tuple[float, float]]:
    """Joint name -> (lower, upper) position limits (rad) of the LWR model, in model order."""
    return {name: (low, high) for name, low, high in _limits()}
