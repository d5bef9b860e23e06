"""Studies over many runs: sweeps, ablations, the paper's experiments, the resolution study, reports."""
