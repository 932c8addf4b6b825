"""The protocols: the paper's isolated and cluttered trials, and VGN/GIGA's clutter removal.

Every protocol is a pure function of (object names, seed, scale), so the scene list is the same for
every policy (a paired design) and for any number of workers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from harness.errors import ConfigError
from harness.protocols.stop_rules import StopRuleName
from harness.protocols.task import SceneKind, SceneTask, draw_objects, scene_seeds

# The paper: each object in 3 poses, one attempt each (20 objects: 60 trials).
ISOLATED_POSES_PER_OBJECT = 3
# The paper: 10 scenes of 5 objects, at most 10 attempts per scene.
CLUTTER_SCENES = 10
CLUTTER_OBJECTS = 5
CLUTTER_MAX_ATTEMPTS = 10
# VGN/GIGA's rounds: 5 objects; the attempt budget only backs up their stop rule.
VGN_OBJECTS = 5
VGN_SCENES = 100
VGN_MAX_ATTEMPTS = 10


@dataclass(frozen=True)
class ProtocolScale:
    """How much of a protocol to run: multiples of the paper's counts (simulation is cheap).

    Attributes:
        repeats: isolated: placements per (object, pose); 1 is the paper's 60 trials for 20 objects.
        scenes: clutter scene count (None: the protocol's default).
    """

    repeats: int = 1
    scenes: int | None = None

    def __post_init__(self) -> None:
        if self.repeats < 1 or (self.scenes is not None and self.scenes < 1):
            raise ConfigError(
                f"repeats (--trials) and scenes (--scenes) must be at least 1, got {self.repeats} and "
                f"{self.scenes}"
            )


def isolated(objects: Sequence[str], seed: int, scale: ProtocolScale = ProtocolScale()) -> list[SceneTask]:
    """Every object in ISOLATED_POSES_PER_OBJECT stable poses, `repeats` placements each, one attempt."""
    combos = [
        (name, pose, rep)
        for name in objects
        for pose in range(ISOLATED_POSES_PER_OBJECT)
        for rep in range(scale.repeats)
    ]
    seeds = scene_seeds("isolated", seed, len(combos))
    return [
        SceneTask("isolated", f"isolated/{i:04d}", i, "isolated", (name,), pose, s, 1)
        for i, ((name, pose, _), s) in enumerate(zip(combos, seeds, strict=True))
    ]


def _clutter(
    protocol: str,
    kind: SceneKind,
    objects: Sequence[str],
    seed: int,
    count: int,
    per_scene: int,
    max_attempts: int,
    stop_rule: StopRuleName,
) -> list[SceneTask]:
    if len(objects) < per_scene:
        raise ConfigError(f"{protocol} needs at least {per_scene} objects in the set, got {len(objects)}")
    seeds = scene_seeds(protocol, seed, count)
    tasks = []
    for i, s in enumerate(seeds):
        names = draw_objects(objects, s, per_scene)
        tasks.append(
            SceneTask(protocol, f"{protocol}/{i:04d}", i, kind, names, 0, s, max_attempts, stop_rule)
        )
    return tasks


def cluttered(objects: Sequence[str], seed: int, scale: ProtocolScale = ProtocolScale()) -> list[SceneTask]:
    """Piles of 5 distinct objects; attempts until cleared or 10 attempts (the paper's rule)."""
    return _clutter(
        "cluttered",
        "pile",
        objects,
        seed,
        scale.scenes or CLUTTER_SCENES,
        CLUTTER_OBJECTS,
        CLUTTER_MAX_ATTEMPTS,
        "budget",
    )


def vgn_pile(objects: Sequence[str], seed: int, scale: ProtocolScale = ProtocolScale()) -> list[SceneTask]:
    """VGN/GIGA pile rounds: stop after 2 consecutive failures or when no grasp is proposed."""
    return _clutter(
        "vgn-pile", "pile", objects, seed, scale.scenes or VGN_SCENES, VGN_OBJECTS, VGN_MAX_ATTEMPTS, "vgn"
    )


def vgn_packed(objects: Sequence[str], seed: int, scale: ProtocolScale = ProtocolScale()) -> list[SceneTask]:
    """VGN/GIGA packed rounds (upright objects), with the VGN stop rule."""
    return _clutter(
        "vgn-packed",
        "packed",
        objects,
        seed,
        scale.scenes or VGN_SCENES,
        VGN_OBJECTS,
        VGN_MAX_ATTEMPTS,
        "vgn",
    )


def paper(objects: Sequence[str], seed: int, scale: ProtocolScale = ProtocolScale()) -> list[SceneTask]:
    """The paper's real-world evaluation: isolated then cluttered."""
    return isolated(objects, seed, scale) + cluttered(objects, seed, scale)


PROTOCOLS: dict[str, Callable[[Sequence[str], int, ProtocolScale], list[SceneTask]]] = {
    "paper": paper,
    "isolated": isolated,
    "cluttered": cluttered,
    "vgn-pile": vgn_pile,
    "vgn-packed": vgn_packed,
}


def check_protocol(name: str) -> None:
    """ConfigError listing the protocols unless `name` is one (before any object is built)."""
    if name not in PROTOCOLS:
        raise ConfigError(f"unknown protocol {name!r}; available: {', '.join(PROTOCOLS)}")


def protocol_tasks(
    name: str, objects: Sequence[str], seed: int, scale: ProtocolScale = ProtocolScale()
) -> list[SceneTask]:
    """The scene list of protocol `name`; ConfigError listing the protocols if unknown."""
    check_protocol(name)
    return PROTOCOLS[name](objects, seed, scale)
