"""Our own KUKA LWR 4+ model: loads offline, matches the published numbers."""

import os
import subprocess
import sys
from importlib import resources

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint

from srnn_drake.station.station import LWR_URL, MakeParser, StationConfig, MakeControlPlant

DEG = np.pi / 180


@pytest.fixture(scope="module")
def arm():
    plant = MultibodyPlant(time_step=0.0)
    (model,) = MakeParser(plant).AddModels(url=LWR_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("link_0", model))
    plant.Finalize()
    return plant


def test_model_files_ship_in_the_package():
    files = resources.files("srnn_drake.models")
    assert files.joinpath("package.xml").is_file()
    assert files.joinpath("lwr/lwr4plus.urdf").is_file()
    text = files.joinpath("lwr/lwr4plus.urdf").read_text()
    assert "drake_models" not in text and "package://" not in text


def test_loads_with_network_disabled_and_keeps_the_policy():
    assert os.environ.get("DRAKE_ALLOW_NETWORK") == "none"  # tests/conftest.py
    plant = MultibodyPlant(time_step=0.001)
    parser = MakeParser(plant)
    assert os.environ["DRAKE_ALLOW_NETWORK"] == "none"
    assert "drake_models" not in parser.package_map().GetPackageNames()
    assert "srnn_drake" in parser.package_map().GetPackageNames()
    parser.AddModels(url=LWR_URL)


def test_plain_parser_fails_under_network_none():
    # Why MakeParser exists: Drake 1.51.1's Parser() itself throws when
    # DRAKE_ALLOW_NETWORK denies package_map (drake_models is registered
    # eagerly).  If this starts passing, MakeParser's workaround can go.
    code = ("from pydrake.multibody.plant import MultibodyPlant\n"
            "from pydrake.multibody.parsing import Parser\n"
            "Parser(MultibodyPlant(0.0))\n")
    env = dict(os.environ, DRAKE_ALLOW_NETWORK="none")
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True)
    assert run.returncode != 0 and "DRAKE_ALLOW_NETWORK" in run.stderr


def test_kinematics_match_published_lengths_and_axes(arm):
    ctx = arm.CreateDefaultContext()
    # Flange height at q = 0: 0.3105 + 0.40 + 0.39 + 0.078 = 1.1785 m.
    X = arm.GetFrameByName("link_7").CalcPoseInWorld(ctx)
    np.testing.assert_allclose(X.translation(), [0, 0, 1.1785], atol=1e-12)
    heights = {"link_2": 0.3105, "link_4": 0.7105, "link_6": 1.1005}
    for name, z in heights.items():
        p = arm.GetFrameByName(name).CalcPoseInWorld(ctx).translation()
        assert p[2] == pytest.approx(z)
    axes = [[0, 0, 1], [0, -1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, 1]]
    for i, axis in enumerate(axes):
        joint = arm.GetJointByName(f"joint_{i + 1}")
        assert isinstance(joint, RevoluteJoint)
        np.testing.assert_allclose(joint.revolute_axis(), axis)


def test_limits(arm):
    pos = np.array([170, 120, 170, 120, 170, 120, 170]) * DEG
    vel = np.array([110, 110, 128, 128, 204, 184, 184]) * DEG
    effort = [176, 176, 100, 100, 100, 38, 38]
    np.testing.assert_allclose(arm.GetPositionUpperLimits(), pos, atol=1e-4)
    np.testing.assert_allclose(arm.GetPositionLowerLimits(), -pos, atol=1e-4)
    np.testing.assert_allclose(arm.GetVelocityUpperLimits(), vel, atol=1e-4)
    actuators = [arm.get_joint_actuator(i) for i in arm.GetJointActuatorIndices()]
    np.testing.assert_allclose([a.effort_limit() for a in actuators], effort)
    for a in actuators:
        assert a.default_gear_ratio() == 160
        assert a.default_rotor_inertia() * a.default_gear_ratio() ** 2 > 0.01


def test_inertias_are_physical(arm):
    ctx = arm.CreateDefaultContext()
    masses = []
    for i in range(8):
        body = arm.GetBodyByName(f"link_{i}")
        M = body.default_spatial_inertia()
        I = M.CalcRotationalInertia().CopyToFullMatrix3()
        # I about the body origin; shift back to the COM for the checks.
        m, c = M.get_mass(), M.get_com()
        I_com = I - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        ev = np.linalg.eigvalsh(I_com)
        assert ev.min() > 0, body.name()
        assert ev[0] + ev[1] >= ev[2] * (1 - 1e-9), body.name()
        masses.append(m)
    assert all(0.1 <= m <= 4.0 for m in masses)
    assert 10 < arm.CalcTotalMass(ctx) < 20
    assert all(1.4 <= m <= 2.4 for m in masses[1:6])  # links 1-5: ~2 kg


def test_tool_stick_and_no_self_contact_at_rest():
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from srnn_drake.station.station import AddLwr, FilterWristCollisions

    config = StationConfig()
    for q in (np.zeros(7), np.array([0.8, -1.5, -2.1, 1.8, -0.5, 1.2, 0.0])):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
        arm = AddLwr(plant, config)
        plant.Finalize()
        FilterWristCollisions(plant, scene_graph, arm)
        diagram = builder.Build()
        ctx = diagram.CreateDefaultContext()
        plant.SetPositions(plant.GetMyContextFromRoot(ctx), q)
        query = scene_graph.get_query_output_port().Eval(
            scene_graph.GetMyContextFromRoot(ctx))
        assert not query.HasCollisions(), q
    tip = MakeControlPlant(config).GetFrameByName("tool_tip")
    assert tip.GetFixedPoseInBodyFrame().translation()[2] == pytest.approx(
        config.tool_length)
