"""The checkout is the package: documented commands work from the repository root.

At the root, ``python -m srnn_drake`` and ``python -c`` import the local
``srnn_drake/`` (the current folder comes first on ``sys.path``), which has no
``diagrams`` or ``models`` subpackage; the packaged scenarios and the arm
model must be found all the same. "checkout" runs Python with ``-S`` and only
the site-packages folders on PYTHONPATH (no ``.pth`` files, so no editable
install): srnn_drake is then importable from the checkout alone.
"""

import os
import re
import site
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODES = ["installed", "checkout"]

pytestmark = pytest.mark.skipif(not (ROOT / "diagrams").is_dir(),
                                reason="needs the repository checkout")


def run_at_root(mode: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python ARGS`` with the repository root as the current folder."""
    env = dict(os.environ, DRAKE_ALLOW_NETWORK="none", MPLBACKEND="Agg")
    command = [sys.executable, *args]
    if mode == "checkout":
        dirs = [p for p in sys.path if p.endswith(("site-packages", "dist-packages"))]
        env["PYTHONPATH"] = os.pathsep.join(dirs or site.getsitepackages())
        command.insert(1, "-S")
    return subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("mode", MODES)
def test_module_help_lists_the_packaged_scenarios(mode):
    run = run_at_root(mode, "-m", "srnn_drake", "run", "--help")
    assert run.returncode == 0, run.stderr
    assert "e1_no_learning" in run.stdout and "crowd_" in run.stdout


@pytest.mark.parametrize("mode", MODES)
def test_module_imports_the_checkout_at_the_root(mode):
    code = "import srnn_drake; print(srnn_drake.__file__)"
    run = run_at_root(mode, "-c", code)
    assert run.returncode == 0, run.stderr
    assert Path(run.stdout.strip()).parent == ROOT / "srnn_drake"


def readme_snippet(duration: float) -> str:
    """The README's Python snippet, simulating ``duration`` seconds instead of 60."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Use it from Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert "AdvanceTo(60.0)" in code
    return code.replace("AdvanceTo(60.0)", f"AdvanceTo({duration})")


def test_readme_snippet_runs_at_the_root_from_the_checkout():
    # The Drake loop: the scenario from diagrams/, the arm from models/.
    run = run_at_root("checkout", "-c", readme_snippet(0.8))
    assert run.returncode == 0, run.stderr
    assert "'segments': 1" in run.stdout


def test_kinematic_run_at_the_root_from_the_checkout(tmp_path):
    run = run_at_root("checkout", "-m", "srnn_drake", "run", "--backend", "kinematic",
                      "--duration", "1.6", "--out", str(tmp_path / "run"), "--quiet")
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "run" / "summary.json").is_file()
