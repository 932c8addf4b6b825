"""A tiny run for the runner tests: three boxes, a small fused view, the scripted test policies."""

from __future__ import annotations

from pathlib import Path

from harness.env.config import EnvConfig
from harness.perception.camera import CameraIntrinsics
from harness.perception.observation import ObservationConfig
from harness.runner.run import RunConfig
from harness.store import TrialRecord

HERE = Path(__file__).resolve().parent
PATHS = (str(HERE), str(HERE.parent))
"""Folders holding the test policies and the tiny env assets (on sys.path and PYTHONPATH)."""
POLICY = "runner_policies:TopDown"
SMALL_VIEW = ObservationConfig(mode="fused", intrinsics=CameraIntrinsics.from_fovy(45.0, 160, 120), n_views=3)


def boxes(count: int = 3) -> tuple:
    import trimesh  # noqa: PLC0415
    from tiny_assets import tiny_asset  # noqa: PLC0415  # pyright: ignore[reportMissingImports]

    return tuple(
        tiny_asset(f"box_{i}", trimesh.creation.box((0.05, 0.05, 0.05 + 0.01 * i))) for i in range(count)
    )


def run_config(
    out: Path,
    workers: int,
    policies: tuple[str, ...] = (POLICY,),
    protocol: str = "isolated",
    objects: int = 3,
    *,
    in_process: bool = False,
) -> RunConfig:
    """The tiny run; `in_process` where the worker pool is not what a test is about (faster)."""
    return RunConfig(
        protocol=protocol,
        object_set="boxes",
        policies=policies,
        seed=0,
        env=EnvConfig(assets=boxes(objects), observation=SMALL_VIEW),
        workers=workers,
        in_process=in_process,
        out_dir=out,
    )


def essence(records: tuple[TrialRecord, ...]) -> list[dict]:
    """Records without wall-clock fields, for exact comparison."""
    out = []
    for r in records:
        d = r.to_json()
        d.pop("started_at_s", None)
        d.pop("wall_times_s", None)
        d["outcome"].pop("timings_s", None)
        out.append(d)
    return out
