"""station.plant (issue 15): validation, wiring, and tracking of the plant configurations."""

import numpy as np
import pytest
from pydrake.multibody.plant import ContactModel, DiscreteContactApproximation
from pydrake.systems.framework import DiagramBuilder

from srnn_drake.bench.station import measure_tracking
from srnn_drake.core.errors import ConfigError
from srnn_drake.scenario import load_scenario
from srnn_drake.station.config import PlantConfig, StationConfig
from srnn_drake.station.station import (AddLwr, AddSimulationPlant, MakeControlPlant, MakeIk,
                                        MakeStation, PlantPdGains)

#: The issue's tracking bars (bench station).
RMS_MM, MAX_MM = 2.0, 5.0


@pytest.mark.parametrize("field, value, message", [
    ("time_step", 0.0, r"station\.plant\.time_step must be in \(0, 0\.01\] s, got 0\.0"),
    ("time_step", -0.001, r"station\.plant\.time_step must be in \(0, 0\.01\]"),
    ("time_step", 0.02, r"station\.plant\.time_step must be in \(0, 0\.01\]"),
    ("time_step", float("nan"), r"station\.plant\.time_step must be in \(0, 0\.01\]"),
    ("actuation", "pd", r"station\.plant\.actuation must be one of "
                        r"\['inverse_dynamics', 'pd_in_plant'\], got 'pd'"),
    ("discrete_contact_approximation", "Sap",
     r"station\.plant\.discrete_contact_approximation must be one of "
     r"\['lagged', 'similar', 'sap', 'tamsi'\], got 'Sap'"),
    ("contact_model", "hydroelastic", r"station\.plant\.contact_model must be one of "
                                      r"\['point', 'hydroelastic_with_fallback'\]"),
])
def test_bad_plant_field_is_a_config_error_naming_field_and_range(field, value, message):
    config = StationConfig()
    setattr(config.plant, field, value)
    with pytest.raises(ConfigError, match=message):
        config.validate()


def test_pd_in_plant_needs_the_sap_solver():
    config = StationConfig(plant=PlantConfig(actuation="pd_in_plant",
                                             discrete_contact_approximation="tamsi"))
    with pytest.raises(ConfigError, match=r"pd_in_plant.*SAP.*got 'tamsi'"):
        config.validate()
    # TAMSI with the inverse-dynamics controller is fine.
    StationConfig(plant=PlantConfig(discrete_contact_approximation="tamsi")).validate()


def test_default_plant_is_the_5ms_inverse_dynamics_plant():
    plant = PlantConfig()
    assert (plant.time_step, plant.actuation, plant.discrete_contact_approximation,
            plant.contact_model) == (0.005, "inverse_dynamics", "lagged", "point")
    assert load_scenario(scenario_name="e1").station.plant == plant
    # The step divides the safety check's and the reference's periods.
    config = StationConfig()
    for period in (config.safety.period, config.tracker.reference_period):
        assert np.isclose(period / plant.time_step, round(period / plant.time_step))


@pytest.mark.parametrize("time_step, kp, kd, ok", [
    (0.005, 900.0, 60.0, True),     # the defaults: h kd = 0.3, h^2 kp = 0.0225
    (0.01, 900.0, 60.0, True),      # 0.6, 0.09
    (0.01, 900.0, 120.0, False),    # h kd = 1.2
    (0.01, 12000.0, 60.0, False),   # h^2 kp = 1.2
])
def test_explicit_feedback_must_be_stable_at_the_step(time_step, kp, kd, ok):
    config = StationConfig(plant=PlantConfig(time_step=time_step))
    config.controller.kp, config.controller.kd = [kp] * 7, [kd] * 7
    if ok:
        config.validate()
        return
    with pytest.raises(ConfigError, match=r"station\.plant\.time_step is too long.*"
                                          r"time_step \* kd < 1.*time_step\^2 \* kp < 1"):
        config.validate()
    # PD in the plant is integrated implicitly: no such limit.
    config.plant.actuation = "pd_in_plant"
    config.validate()


def test_scenario_sets_the_plant_and_names_the_moved_time_step():
    scenario = load_scenario(scenario_name="e1", scenario_text=(
        "station: {plant: {time_step: 0.002, actuation: pd_in_plant, "
        "discrete_contact_approximation: sap}}"))
    assert scenario.station.plant == PlantConfig(
        time_step=0.002, actuation="pd_in_plant", discrete_contact_approximation="sap")
    with pytest.raises(ConfigError, match=r"station\.time_step was replaced by "
                                          r"station\.plant\.time_step"):
        load_scenario(scenario_name="e1", scenario_text="station: {time_step: 0.002}")
    with pytest.raises(ConfigError, match=r"station\.plant\.time_step"):
        load_scenario(scenario_name="e1", scenario_text="station: {plant: {time_step: 1}}")


@pytest.mark.parametrize("name, expected_model, expected_approximation", [
    ("point", ContactModel.kPoint, DiscreteContactApproximation.kLagged),
    ("hydroelastic_with_fallback", ContactModel.kHydroelasticWithFallback,
     DiscreteContactApproximation.kSap),
])
def test_simulation_plant_follows_the_config(name, expected_model, expected_approximation):
    approximation = {DiscreteContactApproximation.kLagged: "lagged",
                     DiscreteContactApproximation.kSap: "sap"}[expected_approximation]
    config = StationConfig(plant=PlantConfig(time_step=0.004, contact_model=name,
                                             discrete_contact_approximation=approximation))
    plant, _ = AddSimulationPlant(DiagramBuilder(), config)
    assert plant.time_step() == 0.004
    assert plant.get_contact_model() == expected_model
    assert plant.get_discrete_contact_approximation() == expected_approximation


def test_pd_in_plant_sets_actuator_gains_and_reports_net_torque():
    config = StationConfig(plant=PlantConfig(actuation="pd_in_plant"))
    station = MakeStation(config)
    plant = station.GetSubsystemByName("plant")
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    assert len(actuators) == 7 and all(a.has_controller() for a in actuators)
    kp_plant = np.array([a.get_controller_gains().p for a in actuators])
    kd_plant = np.array([a.get_controller_gains().d for a in actuators])
    # Acceleration gains times the mass-matrix diagonal at the start pose.
    control = MakeControlPlant(config)
    ik = MakeIk(config, control)
    q0 = ik.solve(config.workspace.to_world(config.initial_position), ik.q_nominal,
                  max_iterations=300).q
    kp, kd = PlantPdGains(control, q0, config.controller)
    assert np.allclose(kp_plant, kp) and np.allclose(kd_plant, kd)
    assert np.allclose(kp / kd, 900.0 / 60.0)
    assert np.all(kp > 900.0 * 0.019)  # at least the wrist's reflected rotor inertia
    # The torque reported is the plant's net actuation (PD + feed-forward).
    context = station.CreateDefaultContext()
    station.GetInputPort("reset").FixValue(context, [0.0])
    torque = station.GetOutputPort("arm_torque").Eval(context)
    assert torque.shape == (7,) and np.all(np.isfinite(torque))
    # Today's controller: no actuator has PD gains.
    plant = MakeStation(StationConfig()).GetSubsystemByName("plant")
    assert not any(plant.get_joint_actuator(i).has_controller()
                   for i in plant.GetJointActuatorIndices())


@pytest.mark.parametrize("plant", [
    PlantConfig(),
    PlantConfig(time_step=0.004, actuation="pd_in_plant"),
], ids=["default_5ms", "pd_4ms"])
def test_plant_configs_track_within_the_bars(plant):
    """A short path (1.5 s each of circle, figure-eight and wobbly path at
    0.144 m/s): the tool at every plan row within the issue's RMS and max
    bars (bench station)."""
    result = measure_tracking(1.5, base=StationConfig(plant=plant))
    assert result["tracking_samples"] == 90
    assert result["tracking_rms_mm"] <= RMS_MM
    assert result["tracking_max_mm"] <= MAX_MM


def test_control_plant_is_unaffected_by_the_plant_config():
    """IK and control use a continuous control plant whatever the simulated step."""
    config = StationConfig(plant=PlantConfig(time_step=0.005))
    assert MakeControlPlant(config).time_step() == 0.0
    builder = DiagramBuilder()
    plant, _ = AddSimulationPlant(builder, config)
    AddLwr(plant, config)
    plant.Finalize()
    assert plant.time_step() == 0.005
