"""Shipping trained weights: the weights file, its loss curve and a model card written from the run.

`graspbench train ship` copies a finished run's detector.pt to `policies/learned/weights/<name>.pt`
and writes `<name>.md`, `<name>_losses.png` and `<name>_reference.npz` (its outputs on a fixed
input, `policies.learned.reference`) beside it. Every number on the card comes from the
run's own records (train_config.json, losses.csv, the weights file's metadata); evaluation results
are linked, not copied, since they live in benchmarks/results/ with the commands that made them.
"""

from __future__ import annotations

import csv
import json
import shutil
import statistics
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from policies.learned.checkpoint import WeightsError, load_detector, load_file
from policies.learned.plot import plot_losses
from policies.learned.reference import detector_reference, save_reference
from policies.learned.train import LOSSES_CSV, SESSIONS, WEIGHTS, cpu_name

# The repository keeps weights small enough to commit (the design card's limit).
MAX_WEIGHTS_BYTES = 20 * 1024**2
# Loss terms the card tabulates, in the order of L_grasp (+ PCR), and the total.
_SKIP = {"global_step", "epoch", "step", "lr", "seconds"}


def sessions_text(run: Path) -> str:
    """The machines of a run's (re)starts, from its sessions.jsonl."""
    path = run / SESSIONS
    if not path.is_file():
        return f"not recorded (no {SESSIONS}); shipped on {cpu_name()}, torch {torch.__version__}"
    seen = []
    for line in path.read_text().splitlines():
        s = json.loads(line)
        text = f"{s['cpu']}, {s['threads']} torch threads, torch {s['torch']}"
        if text not in seen:
            seen.append(text)
    return "; ".join(seen)


def epoch_means(rows: list[dict[str, str]], epoch: int) -> dict[str, float]:
    chosen = [r for r in rows if int(r["epoch"]) == epoch]
    terms = [k for k in rows[0] if k not in _SKIP]
    return {k: statistics.fmean(float(r[k]) for r in chosen) for k in terms}


def loss_rows(run: Path) -> list[dict[str, str]]:
    """The rows of a finished run's losses.csv; WeightsError if it has none."""
    rows = list(csv.DictReader((run / LOSSES_CSV).open()))
    if not rows:
        raise WeightsError(f"{run / LOSSES_CSV} is empty: {run} is not a finished training run")
    return rows


def run_rows(run: Path, rows: list[dict[str, str]], parameters: int, weights: Path) -> list[str]:
    """The training table's rows every card shares: step time, machines, parameters."""
    seconds = [float(r["seconds"]) for r in rows]
    return [
        f"| step time | {sum(seconds) / 3600:.2f} h summed (data loading included; start-up and "
        f"checkpoints not), median {statistics.median(seconds):.2f} s/step |",
        f"| trained on | {sessions_text(run)} |",
        f"| parameters | {parameters:,} ({weights.stat().st_size / 1024**2:.2f} MB file) |",
    ]


def loss_section(rows: list[dict[str, str]], curve: str) -> list[str]:
    """Mean loss terms over the first and the last epoch, as markdown lines."""
    last = max(int(r["epoch"]) for r in rows)
    first, final = epoch_means(rows, 0), epoch_means(rows, last)
    return [
        f"Mean loss terms over the first and the last epoch (curve: `{curve}`):",
        "",
        f"| term | epoch 0 | epoch {last} |",
        "|---|---|---|",
        *(f"| {k} | {first[k]:.4f} | {final[k]:.4f} |" for k in first),
    ]


def model_card(name: str, run: Path, weights: Path) -> str:
    """The markdown card of the weights `weights` trained in run folder `run`."""
    meta = load_file(weights, "detector weights")
    train: dict[str, Any] = meta["train"]
    rows = loss_rows(run)
    parameters = sum(p.numel() for p in load_detector(weights).parameters())
    pcr = train["pcr_config"]
    if train["pcr"]:
        off = [t for t in ("antipodal", "collision", "surface") if not pcr[t]]
        loss = (f"L_grasp + {pcr['weight']} x L_PCR (collision {pcr['collision_m']} m, surface "
                f"{pcr['surface_m']} m{', without ' + ', '.join(off) if off else ''})")  # fmt: skip
    else:
        loss = "L_grasp only (no PCR)"
    flags = ["--pcr"] if train["pcr"] else ["--no-pcr"]
    if train["pcr"] and pcr["collision_m"] > pcr["surface_m"]:
        flags.append("--thresholds paper-text")
    flags += [f"--epochs {train['epochs']}", f"--seed {train['seed']}"]
    lines = [
        f"# Model card: `{name}`",
        "",
        f"The paper's 6-DoF grasp detector (`policies/learned/`, docs/detector.md) trained with {loss}.",
        "",
        "## Reproduce",
        "",
        "```bash",
        "graspbench datagen --split train",
        f"graspbench train detector {' '.join(flags)} --out runs/{name}",
        f"graspbench train ship --out runs/{name} --name {name}",
        "```",
        "",
        "## Training",
        "",
        "| what | value |",
        "|---|---|",
        f"| data | the `train` datagen split, sha256 `{meta['data_sha256']}` |",
        f"| schedule | {train['epochs']} epochs, {len(rows)} steps of batch {train['batch_size']}, "
        f"Adam with OneCycleLR to {train['max_lr']}, yaw augmentation {train['augment']} |",
        f"| seed | {train['seed']} |",
        *run_rows(run, rows, parameters, weights),
        "",
        *loss_section(rows, f"{name}_losses.png"),
        "",
        "## Detector config",
        "",
        "```json",
        json.dumps(meta["config"], indent=1),
        "```",
        "",
        "## Results",
        "",
        "GraspNet AP on the `seen`, `similar` and `novel` splits: benchmarks/results/eval_ap.md.",
        "Physical trials under the paper's protocol: benchmarks/results/ (see benchmarks/README.md).",
        "",
    ]
    return "\n".join(lines)


RESULTS_HEADING = "## Results"


def with_results(card_text: str, results: list[str]) -> str:
    """The card with its Results section replaced by `results` (markdown lines), so measured
    numbers (AP, physics) reach the card by the command that measured them."""
    start = card_text.find(RESULTS_HEADING)
    head = card_text if start < 0 else card_text[:start]
    return head.rstrip() + "\n\n" + "\n".join([RESULTS_HEADING, "", *results]).rstrip() + "\n"


def check_size(source: Path) -> None:
    """WeightsError if `source` is over the size a repository should carry."""
    size = source.stat().st_size
    if size > MAX_WEIGHTS_BYTES:
        limit = MAX_WEIGHTS_BYTES / 1024**2
        raise WeightsError(f"{source} is {size / 1024**2:.1f} MB, over the {limit:g} MB a repository "
                           "should carry; shrink the network or host the file")  # fmt: skip


def ship_files(
    run: Path,
    source: Path,
    name: str,
    dest: Path,
    card_text: str,
    reference: Callable[[Path], dict[str, Any]],
) -> tuple[Path, Path]:
    """Copy a finished run's weights `source` to dest/<name>.pt with its card, loss curve and
    reference prediction (`reference(weights path)`); (weights, card)."""
    check_size(source)
    dest.mkdir(parents=True, exist_ok=True)
    weights, card = dest / f"{name}.pt", dest / f"{name}.md"
    shutil.copyfile(source, weights)
    plot_losses(run / LOSSES_CSV, dest / f"{name}_losses.png")
    save_reference(reference(weights), dest / f"{name}_reference.npz")
    card.write_text(card_text)
    return weights, card


def unfinished(source: Path, run: Path, command: str) -> WeightsError:
    return WeightsError(
        f"{source} does not exist: the run in {run} has not finished; resume it with "
        f"`graspbench train {command} --out {run} --resume` (same options)"
    )


def ship(run: Path, name: str, dest: Path) -> tuple[Path, Path]:
    """Copy run/detector.pt to dest/<name>.pt with its card and loss curve; (weights, card)."""
    source = run / WEIGHTS
    if not source.is_file():
        raise unfinished(source, run, "detector")
    text = model_card(name, run, source)
    return ship_files(run, source, name, dest, text, lambda path: detector_reference(load_detector(path)))
