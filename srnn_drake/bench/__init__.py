"""Benchmarks: the numpy core, the station, the closed loop, the soak."""
