"""C-SJO's test-time refinement (method facts 4.4), batched over every grasp of a scene at once.

Each grasp's translation t, unnormalised approach a, angle code v (theta = atan2(v0, v1) / 2 in
[0, pi)) and width w are free, each with its own Adam learning rate; the depth is fixed. Adam acts
on every element alone, so one optimiser over (G, ...) tensors is G independent optimisations, and
the summed objective gives each grasp its own gradient. Per step, as the authors' code does:

- new gripper surface points at the current width (`gripper_points`), posed by the current grasp;
- the analytic maps D, PD from the grasp's contacts (differentiable), ContactNet's D_hat, PD_hat
  from the posed gripper points (no gradient: they are the targets' side);
- J = L_D + alpha L_PD + gamma L_centre + L_dist + beta (T - S_hat), with L_D, L_PD the contact-map
  losses (`contact_map_loss`), L_centre = relu(min_p relu(|p - t| - 1 mm) - 1 mm) (keeps t within
  about 2 mm of the object), L_dist = the mean over the contacts of relu(delta_c - 10 mm) +
  5 relu(5 mm - delta_c) (a contact 5 to 10 mm from the cloud), T = ln 12 and S_hat ScoreNet's.

A grasp is replaced by its refinement only if both its contact loss (L_D + alpha L_PD) and its score
loss (T - S_hat) end below where they started, and everything is finite (a NaN is never accepted;
the authors' check lets a NaN width through). Grasps scoring above `skip_score_above` are kept as
they are, as the authors skip them. The ablations of the paper's Table 2 switch terms off.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from policies.csjo.contact_geometry import CentredPoints, contact_geometry
from policies.csjo.contact_map import ContactMapForm, contact_map_loss, maps_from_distances
from policies.csjo.contactnet import ContactNet, ProjectedHeads
from policies.csjo.grasp_tensors import GraspTensors, angle_code, angle_from_code
from policies.csjo.gripper_points import GRIPPER_POINTS, gripper_points, pose_points, surface_draws
from policies.csjo.scorenet import FoldedScoreNet, ScoreNet
from policies.gripper import ROBOTIQ_2F85, GripperSpec
from policies.learned.pcr import contact_points
from policies.learned.rotation import approach_angle_to_matrix

# The authors' hard-coded target score T = ln 12.
TARGET_SCORE = math.log(12.0)
# L_centre's two 1 mm slacks; L_dist's band (5 to 10 mm) and the weight of its near side.
CENTRE_SLACK_M = 0.001
CONTACT_FAR_M = 0.01
CONTACT_NEAR_M = 0.005
CONTACT_NEAR_WEIGHT = 5.0


@dataclass(frozen=True)
class CsjoConfig:
    """The refinement's schedule, objective and ablation switches (defaults: the authors' code)."""

    iterations: int = 300
    lr_translation: float = 2e-4
    lr_approach: float = 2e-3
    lr_angle: float = 2e-3
    lr_width: float = 1e-4
    alpha: float = 0.2
    beta: float = 0.1
    gamma: float = 5.0
    target_score: float = TARGET_SCORE
    clamp_score: bool = False
    contact_term: bool = True
    projection_term: bool = True
    score_term: bool = True
    form: ContactMapForm = "code"
    skip_score_above: float | None = 1.0
    gripper_points: int = GRIPPER_POINTS
    record_path: bool = False

    @classmethod
    def paper_text(cls) -> CsjoConfig:
        """The objective as the paper's text gives it: beta = 0.01 and T - min(T, S_hat)."""
        return cls(beta=0.01, clamp_score=True)

    def ablation(self, name: str) -> CsjoConfig:
        """This config with one of the paper's Table 2 ablations (`ABLATIONS`) applied."""
        if name not in ABLATIONS:
            raise ValueError(f"unknown C-SJO ablation {name!r}; valid: {', '.join(ABLATIONS)}")
        return replace(self, **ABLATIONS[name])


# Table 2: without the contact terms, without the score term, the Euclidean map only ("original C-S").
ABLATIONS: dict[str, dict[str, bool]] = {
    "full": {},
    "no-contact": {"contact_term": False},
    "no-score": {"score_term": False},
    "euclidean": {"projection_term": False},
}


@dataclass
class Refinement:
    """The refined grasps (the original where not accepted), which were `accepted` (G,) and
    `active` (G,: optimised at all), each grasp's (contact, score) losses `initial` and `final`
    (G, 2; NaN where not active), and with `record_path` the path (G, iterations + 1, 8): t,
    approach, angle, width."""

    grasps: GraspTensors
    accepted: torch.Tensor
    active: torch.Tensor
    initial: torch.Tensor
    final: torch.Tensor
    path: torch.Tensor | None


@dataclass(frozen=True)
class _Batch:
    """What every step of one refinement shares: the objects' points (G, N, 3) and `valid` (G, N),
    the same centred on their centroids (the distances), the fixed depths (G,), ContactNet's folded
    heads and centroids (G, 1, 3) for these objects, and every step's gripper-surface draws
    (steps, G, P, 4), grasp g's from its own stream."""

    points: torch.Tensor
    valid: torch.Tensor
    cloud: CentredPoints
    depth: torch.Tensor
    heads: ProjectedHeads
    centre: torch.Tensor
    draws: np.ndarray


class Refiner:
    """Refines batches of grasps on their objects' points with a trained ContactNet and ScoreNet."""

    def __init__(
        self,
        contactnet: ContactNet,
        scorenet: ScoreNet,
        config: CsjoConfig | None = None,
        gripper: GripperSpec = ROBOTIQ_2F85,
    ) -> None:
        self.contactnet, self.scorenet = contactnet.eval(), scorenet.eval()
        for parameter in [*contactnet.parameters(), *scorenet.parameters()]:
            parameter.requires_grad_(False)  # gradients go to the grasps only, not to the weights
        self.config, self.gripper = config or CsjoConfig(), gripper
        self.score = FoldedScoreNet(self.scorenet)

    def _losses(
        self, params: dict[str, torch.Tensor], batch: _Batch, step: int
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(J, contact loss, score loss), each (G,), at the current parameters and `step`'s draws."""
        c = self.config
        points, valid, depth = batch.points, batch.valid, batch.depth
        t, width = params["translation"], params["width"]
        rotation = approach_angle_to_matrix(params["approach"], angle_from_code(params["angle_code"]))
        canonical = gripper_points(width.detach().numpy(), depth.numpy(), batch.draws[step], self.gripper)
        canonical_t = torch.from_numpy(canonical).to(points)
        left, right = contact_points(t, rotation, width, depth, self.gripper.contact_h_m)
        geometry = contact_geometry(batch.cloud, t, left, right, rotation[..., 1])
        d, pd = maps_from_distances(geometry.delta, geometry.projected, c.form)
        with torch.no_grad():
            posed = pose_points(canonical_t, t, rotation)
            d_hat, pd_hat = self.contactnet.maps_projected(batch.heads, batch.centre, posed)
        l_d = contact_map_loss(d_hat, d, valid, c.form)
        l_pd = contact_map_loss(pd_hat, pd, valid, c.form)
        contact = l_d + (c.alpha * l_pd if c.projection_term else 0.0)
        s_hat = self.score(points, valid, t, rotation, width, depth, canonical_t)
        score = c.target_score - (torch.clamp(s_hat, max=c.target_score) if c.clamp_score else s_hat)
        nearest = geometry.nearest  # the grasp point's and both contacts' distances to the cloud
        centre = torch.relu(torch.relu(nearest[:, 0] - CENTRE_SLACK_M) - CENTRE_SLACK_M)
        delta = nearest[:, 1:]
        band = torch.relu(delta - CONTACT_FAR_M) + CONTACT_NEAR_WEIGHT * torch.relu(CONTACT_NEAR_M - delta)
        objective = c.gamma * centre + band.mean(dim=1)
        if c.contact_term:
            objective = objective + contact
        if c.score_term:
            objective = objective + c.beta * score
        return objective, contact, score

    def refine(
        self,
        grasps: GraspTensors,
        points: torch.Tensor,
        valid: torch.Tensor,
        streams: Sequence[np.random.Generator],
    ) -> Refinement:
        """Refine G grasps, each on its own object's points (G, N, 3) with `valid` (G, N); grasp g
        draws its gripper points from `streams[g]`. Only the grasps the skip rule leaves active are
        optimised (the others are not in the batch at all); each is refined as it would be alone."""
        if len(streams) != len(grasps.score):
            raise ValueError(f"need one random stream per grasp: {len(streams)} for {len(grasps.score)}")
        c = self.config
        active = torch.ones_like(grasps.score, dtype=torch.bool)
        if c.skip_score_above is not None:
            active = grasps.score <= c.skip_score_above
        rows = torch.nonzero(active).flatten().tolist()
        initial = torch.full((len(active), 2), torch.nan)
        final = initial.clone()
        path = (
            self._snapshot(self._params(grasps))[:, None].repeat(1, c.iterations + 1, 1)
            if c.record_path
            else None
        )
        refined = grasps.map(torch.clone)
        accepted = torch.zeros_like(active)
        if rows:
            index = torch.tensor(rows)
            part = grasps.map(lambda t: t[index])
            out = self._refine_active(part, points[index], valid[index], [streams[i] for i in rows])
            refined.put(index, out.grasps)
            accepted[index], initial[index], final[index] = out.accepted, out.initial, out.final
            if path is not None and out.path is not None:
                path[index] = out.path
        return Refinement(refined, accepted, active, initial, final, path)

    @staticmethod
    def _params(grasps: GraspTensors) -> dict[str, torch.Tensor]:
        return {
            "translation": grasps.translation.detach().clone(),
            "approach": grasps.approach.detach().clone(),
            "angle_code": angle_code(grasps.angle).detach(),
            "width": grasps.width.detach().clone(),
        }

    def _refine_active(
        self,
        grasps: GraspTensors,
        points: torch.Tensor,
        valid: torch.Tensor,
        streams: Sequence[np.random.Generator],
    ) -> Refinement:
        """The optimisation of a batch whose grasps are all active."""
        c = self.config
        with torch.no_grad():
            features, centre = self.contactnet.encode_object(points, valid)
            heads = self.contactnet.project_object(features)
        draws = surface_draws(streams, c.gripper_points, steps=c.iterations + 1)
        cloud = CentredPoints.of(points, centre, valid)
        batch = _Batch(points, valid, cloud, grasps.depth.detach(), heads, centre, draws)
        params = self._params(grasps)
        for value in params.values():
            value.requires_grad_(True)
        rates = {"translation": c.lr_translation, "approach": c.lr_approach, "angle_code": c.lr_angle,
                 "width": c.lr_width}  # fmt: skip
        optimiser = torch.optim.Adam([{"params": [params[k]], "lr": rates[k]} for k in params], fused=True)
        active = torch.ones_like(grasps.score, dtype=torch.bool)
        path = [self._snapshot(params)] if c.record_path else []
        initial = None
        for step in range(c.iterations):
            objective, contact, score = self._losses(params, batch, step)
            if initial is None:
                initial = torch.stack([contact, score], dim=1).detach()
            optimiser.zero_grad(set_to_none=True)
            objective.sum().backward()
            for value in params.values():
                if value.grad is not None:
                    value.grad.nan_to_num_(nan=0.0, posinf=0.0, neginf=0.0)
            optimiser.step()
            if c.record_path:
                path.append(self._snapshot(params))
        with torch.no_grad():
            _, contact, score = self._losses(params, batch, c.iterations)
        final = torch.stack([contact, score], dim=1)
        if initial is None:
            initial = final.clone()
        return self._accept(grasps, params, active, initial, final, path)

    @staticmethod
    def _snapshot(params: dict[str, torch.Tensor]) -> torch.Tensor:
        angle = angle_from_code(params["angle_code"])
        return torch.cat(
            [params["translation"], params["approach"], angle[:, None], params["width"][:, None]], dim=1
        ).detach()

    def _accept(
        self, grasps: GraspTensors, params: dict[str, torch.Tensor], active: torch.Tensor,
        initial: torch.Tensor, final: torch.Tensor, path: list[torch.Tensor],
    ) -> Refinement:  # fmt: skip
        c = self.config
        checks = [c.contact_term, c.score_term]
        better = torch.ones_like(active)
        for column, counted in enumerate(checks):
            if counted:
                better &= final[:, column] < initial[:, column]
        refined = self._snapshot(params)
        finite = torch.isfinite(refined).all(dim=1) & torch.isfinite(final).all(dim=1)
        accepted = active & better & finite
        keep = accepted[:, None]
        out = GraspTensors(
            translation=torch.where(keep, refined[:, :3], grasps.translation),
            approach=torch.where(
                keep, torch.nn.functional.normalize(refined[:, 3:6], dim=1), grasps.approach
            ),
            angle=torch.where(accepted, refined[:, 6], grasps.angle),
            width=torch.where(accepted, refined[:, 7], grasps.width),
            depth=grasps.depth,
            score=grasps.score,
        )
        stacked = torch.stack(path, dim=1) if path else None
        return Refinement(out, accepted, active, initial, final, stacked)
