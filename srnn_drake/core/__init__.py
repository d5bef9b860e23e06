"""The stochastic recurrent spiking network, its learning rule and task logic.

Plain numpy: nothing in this package imports pydrake (a test checks it), so the
science can be run and tested without a simulator.
"""
