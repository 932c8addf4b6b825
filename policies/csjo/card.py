"""Shipping ContactNet and ScoreNet: the weights file, its loss curve and a model card from the run.

`graspbench train ship` on a `train contactnet|scorenet` run copies its `<net>.pt` to
`policies/csjo/weights/<net>.pt` (where `pcr+csjo` loads it) with `<net>.md`, `<net>_losses.png`
and `<net>_reference.npz` (its outputs on a fixed input, `policies.csjo.reference`); every
number on the card comes from the run's own records, as the detector's.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from policies.csjo.contactnet import ContactNet
from policies.csjo.reference import net_reference
from policies.csjo.scorenet import ScoreNet
from policies.csjo.weights import NETS, NetName, load_net
from policies.learned.card import loss_rows, loss_section, run_rows, ship_files, unfinished
from policies.learned.checkpoint import WeightsError, load_file

_WHAT: dict[str, str] = {
    "contactnet": "ContactNet: the contact maps D and PD of a good grasp near the posed gripper "
    "(trained on perturbed good label grasps against the unperturbed grasp's analytic maps)",
    "scorenet": "ScoreNet: ln(1 / mu) of a grasp from the object points around the posed gripper "
    "(trained on good and bad label grasps, Smooth L1)",
}


def net_card(net: NetName, run: Path, weights: Path) -> str:
    """The markdown card of `net`'s weights trained in run folder `run`."""
    meta = load_file(weights, f"{net} weights")
    train = meta["train"]
    rows = loss_rows(run)
    parameters = sum(p.numel() for p in load_net(net, weights).parameters())
    return "\n".join([
        f"# Model card: `{net}`",
        "",
        f"C-SJO's {_WHAT[net]}; docs/csjo.md.",
        "",
        "## Reproduce",
        "",
        "```bash",
        "graspbench datagen --split train",
        f"graspbench train {net} --epochs {train['epochs']} --grasps-per-crop {train['grasps_per_crop']} "
        f"--seed {train['seed']} --out runs/{net}",
        f"graspbench train ship --out runs/{net} --name {net}",
        "```",
        "",
        "## Training",
        "",
        "| what | value |",
        "|---|---|",
        f"| data | object crops of the `train` datagen split, sha256 `{meta['data_sha256']}` |",
        f"| schedule | {train['epochs']} epochs, {len(rows)} steps of {train['batch_size']} crops x "
        f"{train['grasps_per_crop']} grasps, Adam with OneCycleLR to {train['max_lr']} |",
        f"| seed | {train['seed']} |",
        *run_rows(run, rows, parameters, weights),
        "",
        *loss_section(rows, f"{net}_losses.png"),
        "",
        "## Config",
        "",
        "```json",
        json.dumps(meta["config"], indent=1),
        "```",
        "",
    ])  # fmt: skip


def ship_net(run: Path, net: str, dest: Path) -> tuple[Path, Path]:
    """Copy run/<net>.pt to dest/<net>.pt with its card and loss curve; (weights, card)."""
    if net not in NETS:
        raise WeightsError(f"a C-SJO run ships as its network's name ({', '.join(NETS)}), not {net!r}")
    name: NetName = "contactnet" if net == "contactnet" else "scorenet"
    source = run / f"{name}.pt"
    if not source.is_file():
        raise unfinished(source, run, name)
    text = net_card(name, run, source)
    return ship_files(run, source, name, dest, text, lambda path: _reference(name, path))


def _reference(net: NetName, path: Path) -> dict[str, np.ndarray]:
    model = load_net(net, path)
    assert isinstance(model, ContactNet | ScoreNet)
    return net_reference(model)
