"""Contact maps on analytic cases: a point at a contact, on the closing line, beside a contact."""

from __future__ import annotations

import math

import pytest
import torch

from policies.csjo.contact_map import CONTACT_MAP_FORMS, contact_map_loss, contact_maps

LEFT = torch.tensor([[-0.03, 0.0, 0.0]])
RIGHT = torch.tensor([[0.03, 0.0, 0.0]])


def _maps(points: list[list[float]], form: str) -> tuple[torch.Tensor, torch.Tensor]:
    return contact_maps(torch.tensor([points]), LEFT, RIGHT, form)  # type: ignore[arg-type]


def test_code_form_is_one_at_a_contact_and_falls_with_distance() -> None:
    r = 0.01
    d, pd = _maps([[-0.03, 0.0, 0.0], [-0.03, r, 0.0], [-0.03, 0.0, 2 * r]], "code")
    torch.testing.assert_close(d[0, 0], torch.tensor(1.0), atol=1e-5, rtol=0)
    sigmoid = lambda x: 1.0 / (1.0 + math.exp(-x))  # noqa: E731
    expected_d = [2 - 2 * sigmoid(40 * r), 2 - 2 * sigmoid(80 * r)]
    torch.testing.assert_close(d[0, 1:], torch.tensor(expected_d), atol=1e-5, rtol=0)
    # Beside a contact, perpendicular to the closing line: delta sin(phi) = delta.
    torch.testing.assert_close(pd[0, 1:], torch.tensor([2 - 2 * sigmoid(80 * r), 2 - 2 * sigmoid(160 * r)]))


def test_projection_map_is_one_on_the_closing_line_however_far_from_the_contacts() -> None:
    d, pd = _maps([[0.0, 0.0, 0.0], [-0.05, 0.0, 0.0]], "code")
    torch.testing.assert_close(pd[0], torch.ones(2), atol=1e-5, rtol=0)
    assert (d[0] < 0.75).all()  # 2 and 3 cm from the nearer contact


def test_paper_form_is_the_distances() -> None:
    d, pd = _maps([[-0.03, 0.02, 0.0], [-0.06, 0.0, 0.04]], "paper")
    torch.testing.assert_close(d[0], torch.tensor([0.02, 0.05]), atol=1e-6, rtol=0)
    torch.testing.assert_close(pd[0], torch.tensor([0.02, 0.04]), atol=1e-6, rtol=0)


def test_gradients_are_finite_at_a_contact_and_on_the_line() -> None:
    left, right = LEFT.clone().requires_grad_(True), RIGHT.clone().requires_grad_(True)
    points = torch.tensor([[[-0.03, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.01, 0.0]]])
    d, pd = contact_maps(points, left, right)
    (d.sum() + pd.sum()).backward()
    assert left.grad is not None and right.grad is not None
    assert torch.isfinite(left.grad).all() and torch.isfinite(right.grad).all()
    assert left.grad.abs().sum() > 0


def test_losses_vanish_on_equal_maps_and_the_code_loss_ignores_points_far_from_contact() -> None:
    target = torch.tensor([[1.0, 0.5, 0.0]])
    for form in CONTACT_MAP_FORMS:
        assert float(contact_map_loss(target, target, form=form)[0]) == 0.0  # type: ignore[arg-type]
    wrong_far = torch.tensor([[1.0, 0.5, 0.9]])  # wrong only where the target is 0
    assert float(contact_map_loss(wrong_far, target)[0]) == 0.0
    assert float(contact_map_loss(wrong_far, target, form="paper")[0]) == pytest.approx(0.3)
    masked = contact_map_loss(wrong_far, target, torch.tensor([[True, True, False]]), form="paper")
    assert float(masked[0]) == 0.0


def test_unknown_form_lists_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="valid: code, paper"):
        contact_maps(torch.zeros(1, 1, 3), LEFT, RIGHT, "cosine")  # type: ignore[arg-type]
