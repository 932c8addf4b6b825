"""Shipping a ContactNet or ScoreNet run: weights, curve, reference and a card from the run's records."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_csjo_train import BoxCrops, _config

from policies.csjo.card import ship_net
from policies.csjo.reference import net_reference
from policies.csjo.train import CsjoTrainer
from policies.csjo.weights import load_net
from policies.learned.checkpoint import WeightsError
from policies.learned.reference import load_reference


@pytest.mark.parametrize("net", ["contactnet", "scorenet"])
def test_ship_net_writes_weights_card_and_reference(tmp_path: Path, net: str) -> None:
    run, dest = tmp_path / "run", tmp_path / "weights"
    with pytest.raises(WeightsError, match="has not finished"):
        ship_net(run, net, dest)
    CsjoTrainer(_config(net, epochs=2), BoxCrops(2), run).run()
    weights, card = ship_net(run, net, dest)
    assert weights == dest / f"{net}.pt" and (dest / f"{net}_losses.png").is_file()
    stored = load_reference(dest / f"{net}_reference.npz")
    again = net_reference(load_net(net, weights))  # type: ignore[arg-type]
    assert stored.keys() == again.keys() and all(np.array_equal(stored[k], again[k]) for k in stored)
    text = card.read_text()
    assert f"graspbench train ship --out runs/{net} --name {net}" in text
    assert "box-2" in text and "4 steps of 1 crops" in text and "| epoch 1 |" in text


def test_ship_net_refuses_a_name_that_is_not_a_net(tmp_path: Path) -> None:
    with pytest.raises(WeightsError, match="contactnet, scorenet"):
        ship_net(tmp_path, "detector", tmp_path / "weights")
