"""Describe the machine a benchmark ran on, for its results file."""

from __future__ import annotations

import json
import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any


def machine_info(
    packages: tuple[str, ...] = ("mujoco", "coacd", "trimesh", "manifold3d", "libigl", "numpy"),
) -> dict[str, Any]:
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem_gb = None
    try:
        with open("/proc/meminfo") as fh:
            mem_gb = round(int(fh.readline().split()[1]) / 1024**2, 1)
    except (OSError, ValueError, IndexError):
        pass
    versions = {}
    for name in packages:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "absent"
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gb": mem_gb,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "versions": versions,
    }


def write_result(path: Path, command: str, conditions: str, **fields: Any) -> dict[str, Any]:
    """Write (and print) a benchmark's results file: the command that made it, the machine, what
    else ran ("not stated" if empty), then `fields`."""
    result = {
        "command": command,
        "machine": machine_info(),
        "conditions": conditions or "not stated",
        **fields,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return result
