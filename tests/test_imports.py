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


def test_policies_import_neither_harness_nor_torch_outside_the_learned_subpackages() -> None:
    """Every module of `policies` imports no `harness` module (data flows one way); only the learned
    subpackages (`policies.learned`, `policies.csjo`, `policies.training`, built on torch) may
    import torch, and none may pull in the simulator."""
    code = (
        "import importlib, pkgutil, sys, policies\n"
        "names = sorted(m.name for m in pkgutil.walk_packages(policies.__path__, 'policies.'))\n"
        "bad = []\n"
        "for name in names:\n"
        "    before = set(sys.modules)\n"
        "    importlib.import_module(name)\n"
        "    new = set(sys.modules) - before\n"
        "    learned = name.startswith(('policies.learned', 'policies.csjo', 'policies.training'))\n"
        "    banned = [m for m in new if m.startswith('harness.sim') or m == 'mujoco'\n"
        "              or (not learned and (m == 'torch' or m.split('.')[0] == 'harness'))]\n"
        "    if banned:\n"
        "        bad.append(f'{name}: {sorted(banned)[:3]}')\n"
        "print(len(names)); print('\\n'.join(bad))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    count, *bad = done.stdout.strip().splitlines()
    assert int(count) >= 8 and bad == []
