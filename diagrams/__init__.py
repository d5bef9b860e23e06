"""Scenario files of srnn_drake (installed as ``srnn_drake.diagrams``)."""
