"""Protocol scene lists are pure, paired and match the paper's counts."""

from __future__ import annotations

import pytest

from harness.errors import ConfigError
from harness.protocols.protocols import PROTOCOLS, ProtocolScale, protocol_tasks
from harness.protocols.task import SceneTask, scene_seeds

OBJECTS = [f"obj_{i:02d}" for i in range(20)]


def test_paper_counts() -> None:
    tasks = protocol_tasks("paper", OBJECTS, 0)
    iso = [t for t in tasks if t.protocol == "isolated"]
    clutter = [t for t in tasks if t.protocol == "cluttered"]
    assert len(iso) == 60 and all(t.max_attempts == 1 for t in iso)
    assert len(clutter) == 10 and all(len(t.objects) == 5 and t.max_attempts == 10 for t in clutter)
    assert all(len(set(t.objects)) == 5 for t in clutter)  # distinct objects per scene
    assert {(t.objects[0], t.pose_index) for t in iso} == {(o, p) for o in OBJECTS for p in range(3)}


@pytest.mark.parametrize("name", sorted(PROTOCOLS))
def test_pure_function_of_inputs(name: str) -> None:
    assert protocol_tasks(name, OBJECTS, 0) == protocol_tasks(name, OBJECTS, 0)
    assert protocol_tasks(name, OBJECTS, 0) != protocol_tasks(name, OBJECTS, 1)
    ids = [t.scene_id for t in protocol_tasks(name, OBJECTS, 0)]
    assert len(ids) == len(set(ids))


def test_seed_zero_is_a_seed() -> None:
    seeds = scene_seeds("cluttered", 0, 10)
    assert len(set(seeds)) == 10 and all(s > 0 for s in seeds)


def test_scaling_keeps_the_first_scenes() -> None:
    small = protocol_tasks("cluttered", OBJECTS, 3)
    big = protocol_tasks("cluttered", OBJECTS, 3, ProtocolScale(scenes=100))
    assert len(big) == 100 and big[:10] == small
    assert len(protocol_tasks("isolated", OBJECTS, 0, ProtocolScale(repeats=10))) == 600


def test_vgn_rules() -> None:
    tasks = protocol_tasks("vgn-packed", OBJECTS, 0, ProtocolScale(scenes=5))
    assert all(t.stop_rule == "vgn" and t.kind == "packed" for t in tasks)


def test_errors_list_choices() -> None:
    with pytest.raises(ConfigError, match="available: paper"):
        protocol_tasks("papr", OBJECTS, 0)
    with pytest.raises(ConfigError, match="at least 5 objects"):
        protocol_tasks("cluttered", OBJECTS[:3], 0)


def test_task_json_round_trip() -> None:
    task = protocol_tasks("paper", OBJECTS, 0)[-1]
    assert SceneTask.from_json(task.to_json()) == task
