"""ContactNet and ScoreNet training on a synthetic box crop: losses fall, runs resume, weights load."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import torch
from test_nets import TINY_CONTACT, TINY_SCORE
from test_refine import _box_points

from policies.csjo.contactnet import ContactNet
from policies.csjo.sample import CropSample
from policies.csjo.scorenet import ScoreNet
from policies.csjo.train import CsjoTrainConfig, CsjoTrainer
from policies.csjo.weights import load_net
from policies.learned.checkpoint import WeightsError
from policies.training.run import LOSSES_CSV

TOP_DOWN = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]).T  # approach -z, closing y


class BoxCrops:
    """One 6 x 4 x 4 cm box: good grasps across its 4 cm from above, bad ones beside it."""

    def __init__(self, count: int = 1) -> None:
        self.count = count

    def __len__(self) -> int:
        return self.count

    def digest(self) -> str:
        return f"box-{self.count}"

    def sample(self, index: int, rng: np.random.Generator, augment: bool = True) -> CropSample:
        points = _box_points(128).numpy()
        x = rng.uniform(-0.02, 0.02, 4)
        good_t = np.column_stack([x, np.zeros(4), np.full(4, 0.02)])
        bad_t = good_t + np.array([0.06, 0.0, 0.0]) * np.sign(rng.uniform(-1, 1, (4, 1)))
        return CropSample(
            points=points,
            translation=np.concatenate([good_t, bad_t]).astype(np.float32),
            rotation=np.repeat(TOP_DOWN[None], 8, axis=0).astype(np.float32),
            width=np.full(8, 0.05, np.float32),
            depth=np.full(8, 0.02, np.float32),
            score=np.array([np.log(5.0)] * 4 + [0.0] * 4, np.float32),
            good=np.array([True] * 4 + [False] * 4),
        )


def _config(net: str, **overrides) -> CsjoTrainConfig:
    return CsjoTrainConfig(net=net, contactnet=TINY_CONTACT, scorenet=TINY_SCORE, batch_size=1, augment=False,  # type: ignore[arg-type]
                           threads=1, **overrides)  # fmt: skip


def _rows(out: Path) -> list[dict[str, str]]:
    return list(csv.DictReader((out / LOSSES_CSV).open()))


@pytest.mark.parametrize("net", ["contactnet", "scorenet"])
def test_loss_falls_when_overfitting_one_crop(tmp_path: Path, net: str) -> None:
    weights = CsjoTrainer(_config(net, epochs=60, max_lr=3e-3), BoxCrops(), tmp_path).run()
    rows = _rows(tmp_path)
    first = np.mean([float(r["total"]) for r in rows[:5]])
    last = np.mean([float(r["total"]) for r in rows[-5:]])
    assert last < 0.7 * first, (first, last)
    model = load_net(net, weights)  # type: ignore[arg-type]
    assert isinstance(model, ContactNet if net == "contactnet" else ScoreNet)
    if net == "scorenet":
        assert float(rows[-1]["good_minus_bad"]) > 0.5  # failures score low


def test_a_resumed_run_matches_a_straight_one_and_weights_name_their_net(tmp_path: Path) -> None:
    config = _config("scorenet", epochs=3)
    straight = CsjoTrainer(config, BoxCrops(2), tmp_path / "a").run()
    CsjoTrainer(config, BoxCrops(2), tmp_path / "b").run(stop_after=3)
    split = CsjoTrainer(config, BoxCrops(2), tmp_path / "b", resume=True).run()
    a, b = load_net("scorenet", straight).state_dict(), load_net("scorenet", split).state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    with pytest.raises(WeightsError, match="holds 'scorenet' weights, not contactnet"):
        load_net("contactnet", straight)
    with pytest.raises(WeightsError, match="does not exist"):
        load_net("scorenet", tmp_path / "missing.pt")
