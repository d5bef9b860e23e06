"""Test configuration: no network for Drake, no display for matplotlib."""

import os

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
os.environ.setdefault("MPLBACKEND", "Agg")
