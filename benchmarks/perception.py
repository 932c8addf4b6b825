"""Perception speed: depth frames per second at 640 x 480, a fused observation, its parts.

One isolated `realworld` scene on the arm (the default run's cell), observed as the default run
observes it (the fixed view and a TSDF of the wrist sweep). Figures, each the median of
`--repeats` timings:

- depth frames per second through `DepthCamera.render_depth` (scene update, render, read-back and
  the metric conversion), against a bare `mujoco.Renderer` in depth mode on the same model and
  view (the raw baseline; the ratio is the harness's cost), and with segmentation;
- the parts of a fused observation: one sweep view integrated into the TSDF, the surface cloud
  extracted from it, one view back-projected to a cloud (`depth_to_cloud`), and the whole
  `Observer.observe` (every render, fusion, cloud, the fixed-size sampling).

Run:  python -m benchmarks.perception [--repeats 20] [--conditions TEXT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.machine import machine_info
from harness.headless import configure_gl

RESULTS = Path(__file__).parent / "results" / "perception.json"
TARGET_DEPTH_FPS = 100.0


def _median_s(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm: first-use allocations and caches
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=formatter)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--conditions", default="not stated", help="what else ran on the machine")
    args = parser.parse_args()
    configure_gl()  # before MuJoCo is imported: EGL or OSMesa on a headless machine, as the CLI does
    figures = measure(args.repeats)
    out = {"machine": machine_info(("mujoco", "numpy")), "conditions": args.conditions, "figures": figures}
    RESULTS.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(figures, indent=1))


def measure(repeats: int) -> dict[str, Any]:
    """The figures (see the module docstring); imports MuJoCo, so call it after `configure_gl`."""
    import mujoco  # noqa: PLC0415

    from harness.env.config import EnvConfig  # noqa: PLC0415
    from harness.env.grasp_env import IsolatedGraspEnv  # noqa: PLC0415
    from harness.perception.cloud import depth_to_cloud  # noqa: PLC0415
    from harness.perception.observation import (  # noqa: PLC0415
        OBSERVATION_CAMERA,
        SWEEP_GEOM_GROUPS,
        ObservationConfig,
        Observer,
        sweep_poses,
    )
    from harness.perception.render import DepthCamera  # noqa: PLC0415
    from harness.perception.tsdf import TSDFVolume  # noqa: PLC0415

    config = EnvConfig(observation=ObservationConfig(mode="fused"))
    env = IsolatedGraspEnv(config)
    env.reset(seed=0)
    model, data, scene = env.sim_state()
    obs_config = config.observation
    width, height = obs_config.intrinsics.width, obs_config.intrinsics.height
    camera = DepthCamera(model, width, height)
    raw = mujoco.Renderer(model, height, width)
    raw.enable_depth_rendering()

    def bare_depth() -> np.ndarray:
        raw.update_scene(data, OBSERVATION_CAMERA)
        return raw.render()

    lookup = np.full(model.ngeom, -1, np.int32)
    harness_s = _median_s(lambda: camera.render_depth(data, OBSERVATION_CAMERA), repeats)
    bare_s = _median_s(bare_depth, repeats)
    seg_s = _median_s(lambda: camera.render_instances(data, OBSERVATION_CAMERA, lookup), repeats)
    observer = Observer(model, obs_config, {o.instance: i for i, o in enumerate(scene.objects)}, scene.cell)
    poses = sweep_poses(obs_config, scene.cell)
    views = [camera.render_depth(data, OBSERVATION_CAMERA, p, geom_groups=SWEEP_GEOM_GROUPS) for p in poses]

    def fused_volume() -> TSDFVolume:
        volume = observer.empty_volume()
        for depth, pose in zip(views, poses, strict=True):
            volume.integrate(depth, observer.intrinsics, pose)
        return volume

    volume = fused_volume()
    fuse_s = _median_s(fused_volume, max(3, repeats // 4))
    rng = np.random.default_rng(0)
    figures: dict[str, Any] = {
        "depth_fps": round(1.0 / harness_s, 1),
        "depth_fps_bare_renderer": round(1.0 / bare_s, 1),
        "depth_ratio_to_bare": round(harness_s / bare_s, 3),
        "depth_target_fps": TARGET_DEPTH_FPS,
        "segmentation_fps": round(1.0 / seg_s, 1),
        "sweep_views": len(poses),
        "tsdf_integrate_ms_per_view": round(1000 * fuse_s / len(poses), 2),
        "tsdf_extract_cloud_ms": round(1000 * _median_s(volume.extract_cloud, repeats), 2),
        "depth_to_cloud_ms": round(
            1000 * _median_s(lambda: depth_to_cloud(views[0], observer.intrinsics, poses[0]), repeats), 2
        ),
        "observe_ms": round(1000 * _median_s(lambda: observer.observe(data, rng), max(3, repeats // 4)), 1),
        "tsdf_voxels": int(np.prod(volume.shape)),
    }
    for closing in (observer, camera, raw, env):
        closing.close()
    return {"width": width, "height": height, **figures}


if __name__ == "__main__":
    main()
