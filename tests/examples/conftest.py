"""Running the examples as a user would: a fresh interpreter on the script."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


@pytest.fixture
def run_example(tmp_path):
    """run_example(name, *args, network="none", cwd=tmp_path) -> CompletedProcess.

    ``cwd=ROOT`` runs it from the repository root, as the README's commands do.
    """
    def run(name: str, *args: str, network: str = "none",
            cwd: Path | None = None) -> subprocess.CompletedProcess:
        script = EXAMPLES / name
        if not script.exists():
            pytest.skip("examples/ is not installed with the package")
        env = dict(os.environ, DRAKE_ALLOW_NETWORK=network, MPLBACKEND="Agg")
        return subprocess.run([sys.executable, str(script), *args], cwd=cwd or tmp_path,
                              env=env, capture_output=True, text=True, timeout=300)
    return run
