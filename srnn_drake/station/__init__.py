"""The Drake station: models and parser, the station builder, controller, IK, logging and
Meshcat helpers."""
