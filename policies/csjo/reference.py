"""What shipped ContactNet and ScoreNet weights compute on a fixed input (the detector's
`policies.learned.reference`, for C-SJO's networks): written beside the weights by
`graspbench train ship`, replayed by tests/policies/csjo/test_shipped_nets.py."""

from __future__ import annotations

import numpy as np
import torch

from policies.csjo.contactnet import ContactNet
from policies.csjo.gripper_points import GRIPPER_POINTS, gripper_points, pose_points
from policies.csjo.scorenet import ScoreNet
from policies.learned.reference import REFERENCE_SEED, reference_cloud
from policies.learned.rotation import approach_angle_to_matrix

# Eight top-down grasps across the reference box, 2 cm deep, 5 cm open, at spread angles.
_GRASPS = 8


def _inputs(object_points: int) -> tuple[torch.Tensor, ...]:
    points, _ = reference_cloud(2 * object_points)
    box = torch.from_numpy(points[:object_points])[None].expand(_GRASPS, -1, -1).contiguous()
    rng = np.random.default_rng(REFERENCE_SEED)
    t = torch.from_numpy(np.column_stack([rng.uniform(-0.02, 0.02, (_GRASPS, 2)), np.full(_GRASPS, 0.08)]))
    angle = torch.linspace(0.0, 3.0, _GRASPS, dtype=torch.float64)
    rotation = approach_angle_to_matrix(
        torch.tensor([[0.0, 0.0, -1.0]], dtype=torch.float64).expand(_GRASPS, -1), angle
    )
    width, depth = np.full(_GRASPS, 0.05), np.full(_GRASPS, 0.02)
    canonical = gripper_points(width, depth, rng.random((_GRASPS, GRIPPER_POINTS, 4)))
    as_tensor = [torch.from_numpy(a).float() for a in (width, depth, canonical)]
    return (box, t.float(), rotation.float(), *as_tensor)


def net_reference(model: ContactNet | ScoreNet) -> dict[str, np.ndarray]:
    """The network's outputs on the fixed input, in eval mode on the CPU."""
    box, t, rotation, width, depth, canonical = _inputs(model.config.object_points)
    valid = torch.ones(box.shape[:2], dtype=torch.bool)
    model = model.eval()
    with torch.inference_mode():
        if isinstance(model, ContactNet):
            d_hat, pd_hat = model(box, valid, pose_points(canonical, t, rotation))
            return {"d_hat": d_hat.numpy(), "pd_hat": pd_hat.numpy()}
        return {"score": model(box, valid, t, rotation, width, depth, canonical).numpy()}
