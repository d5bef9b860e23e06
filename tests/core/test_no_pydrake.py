"""srnn_drake.core is plain numpy: it must import (and run) without pydrake."""

import pkgutil
import subprocess
import sys
from pathlib import Path

import srnn_drake.core


def test_core_sources_do_not_import_pydrake():
    root = Path(srnn_drake.core.__file__).parent
    for path in root.glob("*.py"):
        for line in path.read_text().splitlines():
            stripped = line.strip()
            assert not (stripped.startswith(("import pydrake", "from pydrake"))), (path, line)


def test_core_imports_with_pydrake_blocked():
    modules = [f"srnn_drake.core.{m.name}" for m in pkgutil.iter_modules(srnn_drake.core.__path__)]
    assert len(modules) >= 10
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'pydrake' or name.startswith('pydrake.'):\n"
        "            raise ImportError('pydrake is blocked')\n"
        "sys.meta_path.insert(0, Block())\n"
        + "".join(f"import {m}\n" for m in modules)
        + "assert not any(k.startswith('pydrake') for k in sys.modules)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
