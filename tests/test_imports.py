"""The harness core imports neither torch nor rerun: workers, the store and the report stay light."""

from __future__ import annotations

import subprocess
import sys

CORE = (
    "harness",
    "harness.cli",
    "harness.cli.commands",
    "harness.runner.run",
    "harness.store",
    "harness.report",
)


def test_core_imports_no_torch_and_no_rerun() -> None:
    code = (
        "import importlib, sys\n"
        f"for name in {CORE!r}:\n"
        "    importlib.import_module(name)\n"
        "print(' '.join(m for m in ('torch', 'rerun') if m in sys.modules))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == ""
