"""`graspbench run`: the main job.

The grasping protocols (isolated and cluttered trials on the UR10e) are not built yet. Until
they are, `run` does what exists for real: it builds the object set through the full asset
pipeline and runs a physical smoke trial on every object: a MuJoCo drop onto a table from each
of its stable poses, which must come to rest without instability. It says so when it runs.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Annotated

import tyro
from rich.console import Console
from rich.table import Table

from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import set_entries
from harness.assets.stable_poses import settle_on_table
from harness.cli.assets_cmd import _build_with_progress, _report_failures


@dataclass(frozen=True)
class Run:
    """Run the main job on an object set (for now: asset build + a drop-test smoke trial per pose)."""

    set_name: Annotated[str, tyro.conf.arg(name="set")] = "realworld"
    """Object set to run on."""
    seed: int = 0
    """Seed of the procedural sets."""
    workers: int = 0
    """Worker processes for building (0: all cores)."""

    def run(self) -> int:
        console = Console()
        console.print(
            "[bold]graspbench run[/]: the grasp protocols are not implemented yet; this run builds "
            f"'{self.set_name}' and drop-tests every object in each of its stable poses."
        )
        start = time.perf_counter()
        cache = AssetCache()
        results = _build_with_progress(
            set_entries(self.set_name, cache, self.seed), PipelineConfig(), cache, self.workers
        )
        table = Table("object", "hulls", "mass kg", "poses", "at rest", "max rest time s", "unstable")
        drops = settled = 0
        for r in results:
            if r.asset is None:
                continue
            a = r.asset
            outcomes = [
                settle_on_table(a.hulls, a.physics, p.rotation_matrix, source=a.name) for p in a.stable_poses
            ]
            drops += len(outcomes)
            settled += sum(o.ok for o in outcomes)
            rest = [o.rest_time_s for o in outcomes if o.rest_time_s is not None]
            unstable = sorted({o.unstable for o in outcomes if o.unstable})
            table.add_row(
                a.name,
                str(a.report.hull_count),
                f"{a.physics.mass_kg:.3f}",
                str(len(outcomes)),
                f"{sum(o.ok for o in outcomes)}/{len(outcomes)}",
                f"{max(rest):.2f}" if rest else "-",
                ", ".join(unstable) or "-",
            )
        Console(width=max(120, console.width)).print(table)
        console.print(f"{settled}/{drops} drops came to rest; {time.perf_counter() - start:.1f} s")
        code = _report_failures(results)
        if settled < drops:
            print("graspbench: error: some drops did not come to rest (see the table)", file=sys.stderr)
            code = max(code, 1)
        return code
