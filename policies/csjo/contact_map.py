"""Contact maps of a grasp on object points: the Euclidean map D and the projection map PD.

For an object point p and the grasp's two contacts (method facts 1.2), delta = the distance to the
nearer contact c*, phi = the angle between p - c* and the closing line. delta sin(phi) is the
distance from p to the line through both contacts, which is how it is computed here (no division
by delta, so the gradient is finite at a contact).

Two forms (method facts 4.1 and 8.4):

- `code` (the authors' `calculate_cmap`, the default): D = 2 - 2 sigmoid(40 delta) and
  PD = 2 - 2 sigmoid(80 delta sin phi), 1 at the contact and falling off with distance;
- `paper` (the paper's equations): D = delta and PD = delta sin phi, in metres.

`contact_map_loss` compares a predicted map with the analytic one as each form is meant to be
compared: the code's target-weighted squared error sum (D_hat - D)^2 D / sum D, which only counts
points near the contacts, or the paper's J_c term |D - D_hat|, averaged over the points.
"""

from __future__ import annotations

from typing import Literal, get_args

import torch

ContactMapForm = Literal["code", "paper"]
CONTACT_MAP_FORMS: tuple[str, ...] = get_args(ContactMapForm)
# The authors' sigmoid sharpness for D and for PD (1/m).
D_SHARPNESS_PER_M = 40.0
PD_SHARPNESS_PER_M = 80.0
# Keeps the square roots differentiable where a point sits on a contact or on the closing line.
_EPS_M2 = 1e-16


def check_form(form: str) -> ContactMapForm:
    """`form` if it is a contact-map form, else a ValueError listing the valid ones."""
    if form not in CONTACT_MAP_FORMS:
        raise ValueError(f"unknown contact-map form {form!r}; valid: {', '.join(CONTACT_MAP_FORMS)}")
    return form  # type: ignore[return-value]


def contact_distances(
    points: torch.Tensor, left: torch.Tensor, right: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """(delta, delta sin phi), each (..., N), of points (..., N, 3) for contacts (..., 3)."""
    to_left, to_right = points - left[..., None, :], points - right[..., None, :]
    sq_left, sq_right = to_left.square().sum(-1), to_right.square().sum(-1)
    delta = torch.sqrt(torch.minimum(sq_left, sq_right) + _EPS_M2)
    axis = torch.nn.functional.normalize(right - left, dim=-1)[..., None, :]
    perpendicular = torch.linalg.cross(to_left, axis.expand_as(to_left), dim=-1)
    return delta, torch.sqrt(perpendicular.square().sum(-1) + _EPS_M2)


def contact_maps(
    points: torch.Tensor, left: torch.Tensor, right: torch.Tensor, form: ContactMapForm = "code"
) -> tuple[torch.Tensor, torch.Tensor]:
    """(D, PD), each (..., N), of object points (..., N, 3) for a grasp's contacts (..., 3);
    differentiable in the contacts."""
    return maps_from_distances(*contact_distances(points, left, right), form)


def maps_from_distances(
    delta: torch.Tensor, projected: torch.Tensor, form: ContactMapForm = "code"
) -> tuple[torch.Tensor, torch.Tensor]:
    """(D, PD) from each point's delta and delta sin phi (`contact_distances`), in `form`."""
    if check_form(form) == "paper":
        return delta, projected
    return 2.0 - 2.0 * torch.sigmoid(D_SHARPNESS_PER_M * delta), 2.0 - 2.0 * torch.sigmoid(
        PD_SHARPNESS_PER_M * projected
    )


def contact_map_loss(
    predicted: torch.Tensor,
    target: torch.Tensor,
    valid: torch.Tensor | None = None,
    form: ContactMapForm = "code",
) -> torch.Tensor:
    """(...,) loss between maps (..., N) over the `valid` (..., N) points (default: all)."""
    mask = torch.ones_like(target) if valid is None else valid.to(target.dtype)
    if check_form(form) == "paper":
        return ((predicted - target).abs() * mask).sum(-1) / mask.sum(-1).clamp_min(1.0)
    weight = target * mask
    return ((predicted - target).square() * weight).sum(-1) / weight.sum(-1).clamp_min(1e-6)
