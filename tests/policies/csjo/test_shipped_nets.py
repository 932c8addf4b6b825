"""Shipped ContactNet and ScoreNet weights load and compute what they computed when they shipped."""

from __future__ import annotations

import numpy as np
import pytest

from policies.csjo.contactnet import ContactNet
from policies.csjo.reference import net_reference
from policies.csjo.scorenet import ScoreNet
from policies.csjo.weights import NETS, load_net, shipped_path
from policies.learned.reference import load_reference

SHIPPED = [net for net in NETS if shipped_path(net).is_file()]


@pytest.mark.parametrize("net", SHIPPED)
def test_shipped_net_reproduces_its_reference(net: str) -> None:
    model = load_net(net)  # type: ignore[arg-type]
    assert isinstance(model, ContactNet if net == "contactnet" else ScoreNet)
    reference = shipped_path(net).with_name(f"{net}_reference.npz")  # type: ignore[arg-type]
    assert reference.is_file(), f"{reference} is missing: ship the run again (`graspbench train ship`)"
    stored = load_reference(reference)
    for name, value in net_reference(model).items():
        np.testing.assert_allclose(value, stored[name], atol=1e-4, rtol=1e-4, err_msg=name)


def test_both_nets_ship() -> None:
    assert SHIPPED == list(NETS), f"shipped: {SHIPPED}; train and ship the others (docs/csjo.md)"
