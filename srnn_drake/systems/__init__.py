"""Drake LeafSystems of srnn_drake: thin adapters over ``srnn_drake.core``."""
