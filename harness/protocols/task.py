"""A scene task: one scene of a protocol, with the rules for attempting it.

A task carries no simulator state: the scene itself is rebuilt from (kind, objects, pose index,
seed) by harness.scene, so two policies run on the same task see the same scene exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from harness.protocols.stop_rules import StopRuleName

SceneKind = Literal["isolated", "pile", "packed"]
SCENE_KINDS: tuple[str, ...] = get_args(SceneKind)


@dataclass(frozen=True)
class SceneTask:
    """One scene of a protocol.

    Attributes:
        protocol: the protocol's name.
        scene_id: stable identifier, unique within the protocol (e.g. "isolated/017").
        index: position in the protocol's list.
        kind: how the scene is made.
        objects: asset names in the scene (one for isolated).
        pose_index: for isolated scenes, which stable pose (taken modulo the object's pose count).
        seed: seeds the scene's placement and everything random in its attempts.
        max_attempts: attempt budget for the scene.
        stop_rule: when a scene ends before its budget (harness.protocols.stop_rules).
    """

    protocol: str
    scene_id: str
    index: int
    kind: SceneKind
    objects: tuple[str, ...]
    pose_index: int
    seed: int
    max_attempts: int
    stop_rule: StopRuleName = "budget"

    def rng(self) -> np.random.Generator:
        """The scene's own generator: independent of worker count and of the other scenes."""
        return np.random.default_rng(self.seed)

    def to_json(self) -> dict[str, Any]:
        return {
            "protocol": self.protocol,
            "scene_id": self.scene_id,
            "index": self.index,
            "kind": self.kind,
            "objects": list(self.objects),
            "pose_index": self.pose_index,
            "seed": self.seed,
            "max_attempts": self.max_attempts,
            "stop_rule": self.stop_rule,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> SceneTask:
        return cls(
            protocol=str(data["protocol"]),
            scene_id=str(data["scene_id"]),
            index=int(data["index"]),
            kind=data["kind"],
            objects=tuple(data["objects"]),
            pose_index=int(data["pose_index"]),
            seed=int(data["seed"]),
            max_attempts=int(data["max_attempts"]),
            stop_rule=data["stop_rule"],
        )


def scene_seeds(protocol: str, seed: int, count: int) -> list[int]:
    """`count` independent 63-bit seeds for the scenes of `protocol` under the run seed `seed`.

    Derived with SeedSequence from (seed, a stable digest of the protocol name), so every protocol
    gets its own streams and seed 0 is a seed like any other.
    """
    digest = int.from_bytes(protocol.encode(), "little") % (2**63)
    children = np.random.SeedSequence([seed, digest]).spawn(count)
    return [int(c.generate_state(1, np.uint64)[0] >> np.uint64(1)) for c in children]


def draw_objects(names: Sequence[str], seed: int, count: int) -> tuple[str, ...]:
    """The `count` distinct objects of a clutter scene with this seed, in set order.

    Drawn without replacement from the scene's own stream: the protocols use it for their scene
    lists and the clutter env for `reset(seed=...)`, so both hold the same objects.
    """
    if count > len(names):
        raise ValueError(f"a scene of {count} distinct objects needs at least {count}, got {len(names)}")
    chosen = np.random.default_rng(seed).choice(len(names), size=count, replace=False)
    return tuple(names[int(j)] for j in sorted(chosen))
