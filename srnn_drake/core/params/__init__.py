"""Parameter dataclasses of the network, the planner and the learner, one module each.

Plain mutable dataclasses with list fields, so that scenario files can hold
them (Drake's ``yaml_load_typed`` rejects tuples and frozen dataclasses).
Defaults follow DESIGN §2; ``validate()`` raises ``ConfigError`` naming the
field and its allowed range. No ``from __future__ import annotations`` here:
the YAML loader reads the field types at run time.
"""

from srnn_drake.core.params.learner import (DATA_AFTER_STOP, DIMENSION_RULES, ENCODING_MODES,
                                            FORGETTING_OFF, GATINGS, LEARN_STOPPED, METRICS,
                                            PRESETS, REOPEN_CLOCKS, REPLAY_MODES, LearnerParams)
from srnn_drake.core.params.network import (CODINGS, SPIKING_MODES, WEIGHT_STORAGES,
                                            NetworkParams)
from srnn_drake.core.params.planner import (INHIBITIONS, PLANNER_METHODS, ROUTES,
                                            START_AFTER_STOP, START_MODES, STOP_NORMALS,
                                            VETO_ARMS, VETO_SCOPES, PlannerParams)

__all__ = ["CODINGS", "DATA_AFTER_STOP", "DIMENSION_RULES", "ENCODING_MODES", "FORGETTING_OFF",
           "GATINGS", "INHIBITIONS", "LEARN_STOPPED", "LearnerParams", "METRICS",
           "NetworkParams", "PLANNER_METHODS", "PRESETS", "PlannerParams", "REOPEN_CLOCKS",
           "REPLAY_MODES", "ROUTES", "SPIKING_MODES", "START_AFTER_STOP", "START_MODES",
           "STOP_NORMALS", "VETO_ARMS", "VETO_SCOPES", "WEIGHT_STORAGES"]
