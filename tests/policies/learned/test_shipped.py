"""Shipped detector weights load and compute what they computed when they shipped; an unshipped
one is a clear error naming the commands that make it."""

from __future__ import annotations

import numpy as np
import pytest

from policies.learned.checkpoint import WeightsError, load_detector
from policies.learned.policy import SHIPPED, weights_path
from policies.learned.reference import detector_reference, load_reference
from policies.registry import get_policy


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_detector_reproduces_its_reference_or_says_how_to_make_it(name: str) -> None:
    path = weights_path(name)
    if not path.is_file():
        with pytest.raises(WeightsError, match=rf"train detector .*--out runs/{name}.*train ship"):
            get_policy(name)
        return
    reference = path.with_name(f"{name}_reference.npz")
    assert reference.is_file(), f"{reference} is missing: ship the run again (`graspbench train ship`)"
    stored = load_reference(reference)
    computed = detector_reference(load_detector(path))
    np.testing.assert_array_equal(computed["seed_index"], stored["seed_index"])
    for key, value in computed.items():
        np.testing.assert_allclose(value, stored[key], atol=1e-4, rtol=1e-4, err_msg=key)
