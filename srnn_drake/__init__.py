"""srnn_drake: online obstacle learning with a stochastic recurrent spiking network on Drake."""

__version__ = "0.1.0"
