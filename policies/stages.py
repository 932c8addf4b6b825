"""What a policy did on its way to its grasps, for recordings: named grasp sets and optimisation paths.

A policy that refines its grasps (C-SJO) sets `last_stages` in each `plan` call to the grasps it had
at each stage, so a recording can show each grasp before and after, which refinements were kept,
and the path each took. It is optional and never changes what the policy returns; `plan_stages`
reads it and tolerates policies without one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from policies.grasp import Grasp


@dataclass(frozen=True)
class PlanStage:
    """The grasps a policy had at one stage of a plan.

    Attributes:
        name: the stage, e.g. "detector" or "refined" (an entity path component: no slashes).
        grasps: the grasps at this stage, in one order across a policy's stages.
        accepted: per grasp, whether this stage's change was kept (None: not a decision).
        paths_m: (G, K, 3) each grasp's translation over K steps of an optimisation, or None.
    """

    name: str
    grasps: tuple[Grasp, ...]
    accepted: tuple[bool, ...] | None = None
    paths_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name:
            raise ValueError(f"a plan stage's name must be non-empty without '/', got {self.name!r}")
        count = len(self.grasps)
        if self.accepted is not None and len(self.accepted) != count:
            raise ValueError(f"stage {self.name!r}: {len(self.accepted)} accepted flags for {count} grasps")
        if self.paths_m is not None and (self.paths_m.ndim != 3 or self.paths_m.shape[::2] != (count, 3)):
            raise ValueError(f"stage {self.name!r}: paths_m {self.paths_m.shape} is not ({count}, K, 3)")


def plan_stages(policy: object) -> tuple[PlanStage, ...]:
    """The stages of the policy's last plan (its optional `last_stages`), or () if it keeps none."""
    stages = getattr(policy, "last_stages", ())
    return tuple(s for s in stages if isinstance(s, PlanStage))
