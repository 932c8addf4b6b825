"""`graspbench run`, `report` and `compare`: run protocols, write reports, compare runs."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import tyro
from rich.console import Console

from harness.cli.progress import progress_display
from harness.env.config import EnvConfig
from harness.errors import ConfigError
from harness.perception.observation import ObservationConfig
from harness.protocols.protocols import PROTOCOLS, ProtocolScale
from harness.report.summary import write_report
from harness.runner.run import STORE_FILE, RunConfig, run
from harness.runner.scene_job import RETRY_ON_RESUME
from harness.store import TrialRecord, TrialStore
from harness.versions import version_differences

#: The paper's comparison: its baseline detector against PCR + C-SJO, paired on the same scenes.
DEFAULT_POLICIES = ("baseline", "pcr+csjo")
# `--quick`: a smoke run of the whole pipeline in a few minutes (not a measurement).
QUICK_OBJECTS = 5
QUICK_SCENES = 1


@dataclass(frozen=True)
class Run:
    """Run a protocol for each policy on identical scenes, store every trial, write the report.

    With no arguments: the paper's protocol (isolated + cluttered) on `realworld` with the paper's
    comparison, the learned detector without PCR (`baseline`) against PCR refined by C-SJO
    (`pcr+csjo`), printed as the paper's table with intervals and the paired comparison, the
    paper's real-robot numbers beside it. Trials are committed as they finish; `--resume`
    continues a killed run.
    """

    protocol: Annotated[str, tyro.conf.arg(help=f"one of {', '.join(PROTOCOLS)}")] = "paper"
    set_name: Annotated[str, tyro.conf.arg(name="set")] = "realworld"
    """Object set to draw scenes from."""
    policies: tuple[str, ...] = DEFAULT_POLICIES
    """Policy names or module:attr specs; the first is the baseline of the comparison."""
    seed: int = 0
    """Run seed; every scene's seed derives from it."""
    trials: int = 1
    """Isolated trials per (object, stable pose), each a new placement: 10 gives 10x the paper's 60."""
    scenes: int | None = None
    """Clutter scene count (default: the protocol's, 10 for the paper)."""
    objects: int | None = None
    """Use only the first N objects of the set (quick experiments)."""
    workers: int = 0
    """Worker processes (0: all cores; with --executor ray, one per CPU of the cluster). Results do
    not depend on it."""
    executor: Literal["local", "ray"] = "local"
    """Where scene jobs run: worker processes here, or Ray actors (pip install 'graspbench[ray]';
    docs/guide/run-on-a-cluster.md). The same records either way."""
    address: str | None = None
    """With --executor ray: the cluster to join ("auto": one `ray start` runs here; "ray://HOST:10001";
    default: a local Ray instance for this run)."""
    robot: Literal["arm", "floating"] = "arm"
    """UR10e + 2F-85, or the floating 2F-85 (VGN-like)."""
    observation: Literal["single", "fused"] = "fused"
    """One fixed camera, or a TSDF fused from wrist-sweep views (as the paper's KinectFusion)."""
    noise: str = "none"
    """Depth noise model: none, dex or realsense."""
    out: Path = Path("runs/latest")
    """Run folder: trials.sqlite, report.md, summary.json, plots."""
    resume: bool = False
    """Continue the run in --out instead of refusing to touch it."""
    quick: bool = False
    """Smoke run: 5 objects, 1 clutter scene."""
    record: bool = True
    """Write a rerun recording (.rrd) of every scene under RUN/recordings (see `graspbench view`);
    about 1.3 MB an isolated scene and 2.7 MB a pile, no measurable time (--no-record to skip)."""
    recording_layout: Literal["scene", "run"] = "scene"
    """"scene": one .rrd per scene; "run": also one merged .rrd per policy (recordings/POLICY.rrd)."""

    def run(self) -> int:
        store_path = self.out / STORE_FILE
        if store_path.exists() and not self.resume:
            raise ConfigError(
                f"{self.out} already holds a run; pass --resume to continue it or another --out"
            )
        console = Console(stderr=True)
        objects = QUICK_OBJECTS if self.quick else self.objects
        scenes = QUICK_SCENES if self.quick and self.scenes is None else self.scenes
        env = EnvConfig(
            object_set=self.set_name,
            robot=self.robot,
            observation=ObservationConfig(mode=self.observation, noise=self.noise),
        )
        config = RunConfig(
            protocol=self.protocol,
            object_set=self.set_name,
            policies=self.policies,
            max_objects=objects,
            seed=self.seed,
            scale=ProtocolScale(repeats=self.trials, scenes=scenes),
            env=env,
            workers=self.workers,
            executor=self.executor,
            address=self.address,
            out_dir=self.out,
            record=self.record,
            recording_layout=self.recording_layout,
        )
        start = time.perf_counter()
        print(
            f"graspbench run: {self.protocol} on {self.set_name} for {', '.join(self.policies)}, seed "
            f"{self.seed}, {self.robot} robot, GL {os.environ.get('MUJOCO_GL', 'default')}, into {self.out}",
            flush=True,
        )
        with progress_display(console) as show:
            run(config, on_progress=show)
        print(f"ran in {time.perf_counter() - start:.0f} s; trials in {store_path}", flush=True)
        _say_worker_deaths(store_path, self.out)
        return _report([self.out], self.out)


def _say_worker_deaths(store_path: Path, out: Path) -> None:
    """Name the scenes whose worker died (recorded as harness_error) and how to retry them."""
    with TrialStore(store_path) as store:
        dead = [
            f"{r.policy} {r.scene_id}"
            for rid in store.run_ids()
            for r in store.records(rid)
            if r.extra.get(RETRY_ON_RESUME)
        ]
    if dead:
        print(
            f"graspbench: {len(dead)} scene(s) lost their worker and are recorded as harness_error "
            f"({', '.join(dead[:5])}{', ...' if len(dead) > 5 else ''}); "
            f"`graspbench run --out {out} --resume` runs them again",
            file=sys.stderr,
        )


@dataclass(frozen=True)
class Report:
    """Write report.md, summary.json and plots for a run folder, and print the paper-style table."""

    run_dir: tyro.conf.Positional[Path]
    """A folder written by `graspbench run`."""

    def run(self) -> int:
        return _report([self.run_dir], self.run_dir)


@dataclass(frozen=True)
class Compare:
    """Compare the policies of several runs side by side, with paired statistics on shared scenes."""

    run_dirs: tyro.conf.Positional[tuple[Path, ...]]
    """Run folders; the first run's first policy is the baseline."""
    out: Path = Path("runs/compare")
    """Where to write the comparison report."""

    def run(self) -> int:
        if len(self.run_dirs) < 1:
            raise ConfigError("compare needs at least one run folder")
        return _report(list(self.run_dirs), self.out)


def _records(run_dirs: list[Path]) -> dict[str, list[TrialRecord]]:
    out: dict[str, list[TrialRecord]] = {}
    versions: dict[str, dict[str, str]] = {}
    for folder in run_dirs:
        path = folder / STORE_FILE
        if not path.is_file():
            raise ConfigError(
                f"{folder} holds no run ({STORE_FILE} missing); run `graspbench run --out {folder}`"
            )
        with TrialStore(path) as store:
            for rid in store.run_ids():
                name = rid if rid not in out else f"{rid} ({folder.name})"
                out[name] = list(store.records(rid))
                versions[name] = store.run_info(rid).config.get("versions", {})
    _warn_on_version_mix(versions)
    return {k: v for k, v in out.items() if v}


def _warn_on_version_mix(versions: dict[str, dict[str, str]]) -> None:
    """Say so when the runs compared were made with different outcome-deciding versions."""
    names = list(versions)
    for name in names[1:]:
        diffs = version_differences(versions[names[0]], versions[name])
        if diffs:
            print(
                f"graspbench: warning: {names[0]!r} and {name!r} were made with different versions "
                f"({'; '.join(diffs)}): differences between them may come from the installs, not the "
                "policies. Rerun both with the pinned versions (constraints.txt) to compare them fairly",
                file=sys.stderr,
            )


def _report(run_dirs: list[Path], out: Path) -> int:
    records = _records(run_dirs)
    if not records:
        raise ConfigError(f"no trials recorded in {', '.join(map(str, run_dirs))}")
    paths = write_report(records, out)
    text = paths.report_md.read_text()
    cut = text.find("\n## Per object")
    print(text if cut < 0 else text[:cut])
    print(
        f"report: {paths.report_md} (plots: {paths.rates_png.name}, {paths.causes_png.name})", file=sys.stderr
    )
    return 0
