"""Robot and scene model files of srnn_drake (installed as ``srnn_drake.models``)."""
