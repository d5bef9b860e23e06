"""The station's inverse-dynamics controller (C++ systems only)."""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamics, InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Gain, MatrixGain

from srnn_drake.station.config import ControllerGains


class PdInverseDynamicsController(Diagram):
    """Drake's InverseDynamicsController without its PID integrator (ki = 0).

    tau = ID(q, v, a_d + kp (q_d - q) + kd (v_d - v)), from C++ primitives
    (Gain, Adder, MatrixGain, InverseDynamics): no continuous state.  Ports
    as the InverseDynamicsController's: ``estimated_state``,
    ``desired_state``, ``desired_acceleration`` in, ``actuation`` out (for
    a plant whose actuation matrix is the identity).  Holds the control
    plant, which InverseDynamics only points to.
    """

    def __init__(self, control_plant: MultibodyPlant, kp, kd) -> None:
        super().__init__()
        self._control_plant = control_plant  # keeps the plant alive
        n = control_plant.num_positions()
        kp, kd = np.asarray(kp, float), np.asarray(kd, float)
        builder = DiagramBuilder()
        negate = builder.AddNamedSystem("negate_state", Gain(-1.0, 2 * n))
        error = builder.AddNamedSystem("state_error", Adder(2, 2 * n))
        pd = builder.AddNamedSystem("pd", MatrixGain(np.hstack([np.diag(kp), np.diag(kd)])))
        command = builder.AddNamedSystem("commanded_acceleration", Adder(2, n))
        dynamics = builder.AddNamedSystem("inverse_dynamics", InverseDynamics(control_plant))
        builder.Connect(negate.get_output_port(), error.get_input_port(1))
        builder.Connect(error.get_output_port(), pd.get_input_port())
        builder.Connect(pd.get_output_port(), command.get_input_port(0))
        builder.Connect(command.get_output_port(),
                        dynamics.get_input_port_desired_acceleration())
        builder.ExportInput(negate.get_input_port(), "estimated_state")
        builder.ConnectToSame(negate.get_input_port(),
                              dynamics.get_input_port_estimated_state())
        builder.ExportInput(error.get_input_port(0), "desired_state")
        builder.ExportInput(command.get_input_port(1), "desired_acceleration")
        builder.ExportOutput(dynamics.get_output_port_generalized_force(), "actuation")
        builder.BuildInto(self)


class FeedForwardController(Diagram):
    """The inverse-dynamics feed-forward alone: tau_ff = ID(q, v, a_d) = M(q) a_d + c(q, v).

    For PD-controlled actuators in the plant (``PlantConfig.actuation =
    "pd_in_plant"``), where the plant closes the PD loop itself.  Ports:
    ``estimated_state``, ``desired_acceleration`` in, ``actuation`` out.
    """

    def __init__(self, control_plant: MultibodyPlant) -> None:
        super().__init__()
        self._control_plant = control_plant  # keeps the plant alive
        builder = DiagramBuilder()
        dynamics = builder.AddNamedSystem("inverse_dynamics", InverseDynamics(control_plant))
        builder.ExportInput(dynamics.get_input_port_estimated_state(), "estimated_state")
        builder.ExportInput(dynamics.get_input_port_desired_acceleration(),
                            "desired_acceleration")
        builder.ExportOutput(dynamics.get_output_port_generalized_force(), "actuation")
        builder.BuildInto(self)


def MakeFeedForward(control_plant: MultibodyPlant) -> Diagram:
    """A ``FeedForwardController`` named ``controller``."""
    controller = FeedForwardController(control_plant)
    controller.set_name("controller")
    return controller


def MakeController(control_plant: MultibodyPlant, gains: ControllerGains) -> Diagram:
    """The station's inverse-dynamics controller, named ``controller``.

    With ki = 0 (the default) a ``PdInverseDynamicsController``: the same
    torques as Drake's InverseDynamicsController (bit-identical runs,
    measured), but no continuous state.  The PID integrator's state is
    multiplied by ki = 0 and never changes the torque, yet integrating it
    made the Simulator run its error-controlled RK3 between the 1 ms plant
    steps, evaluating every subsystem's time derivatives -- through pybind
    for each Python LeafSystem -- several times per step (docs/speed.md).
    With any ki != 0, Drake's InverseDynamicsController itself.
    """
    kp, ki, kd = (np.asarray(g, float) for g in (gains.kp, gains.ki, gains.kd))
    n = control_plant.num_positions()
    if np.any(ki != 0.0) or not np.array_equal(control_plant.MakeActuationMatrix(), np.eye(n)):
        controller = InverseDynamicsController(control_plant, kp, ki, kd,
                                               has_reference_acceleration=True)
    else:
        controller = PdInverseDynamicsController(control_plant, kp, kd)
    controller.set_name("controller")
    return controller
