"""rerun recordings of trials: the scene, what the camera saw, the candidate and executed grasps,
the robot's motion and the finger contacts over simulated time, and the outcome.

One `.rrd` file per scene (one job), written by the worker that ran it; `rerun FILE.rrd` (or
`graspbench view RUN`) opens it. Timelines: `attempt` (sequence) and `sim_time` (seconds).
Nothing here runs unless a run asks for recordings.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from harness.execution.outcome import GraspOutcome
from harness.scene.spec import SceneAsset, SceneSpec
from policies.grasp import Grasp
from policies.gripper import GripperSpec
from policies.observation import CLOUD, CLOUD_MASK, DEPTH, EXTRINSICS, INTRINSICS
from policies.stages import PlanStage

APPLICATION_ID = "graspbench"
CANDIDATES_SHOWN = 10
CLOUD_RADIUS_M = 0.0015
STAGE_COLOUR = (150, 150, 150)
ACCEPTED_COLOUR = (60, 220, 90)
REJECTED_COLOUR = (240, 150, 40)
PATH_COLOUR = (250, 230, 60)
OBJECT_COLOURS = ((217, 115, 64), (77, 140, 204), (115, 179, 89), (204, 179, 77), (153, 102, 179))


def gripper_wireframe(grasp: Grasp, gripper: GripperSpec) -> list[np.ndarray]:
    """Line strips (each (k, 3)) outlining the fingers and the palm of `grasp` in the world."""
    strips = []
    for box in (*gripper.finger_boxes(grasp), gripper.palm_box(grasp)):
        c = box.corners()  # (8, 3)
        order = [0, 1, 3, 2, 0, 4, 5, 7, 6, 4]
        strips.append(c[order])
        strips.extend(c[[a, b]] for a, b in ((1, 5), (3, 7), (2, 6)))
    return strips


def score_colour(score: float, low: float, high: float) -> tuple[int, int, int]:
    """Red (worst) to green (best) across the shown candidates."""
    t = 0.5 if high <= low else (score - low) / (high - low)
    return int(255 * (1 - t)), int(255 * t), 40


class SceneRecorder:
    """Writes one scene's recording; call the log_* methods as the job proceeds, then close()."""

    def __init__(self, path: Path, recording_id: str, gripper: GripperSpec) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.gripper = gripper
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self.rec.save(str(path))
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._robot_bodies: list[int] = []

    def log_scene(
        self, model: mujoco.MjModel, data: mujoco.MjData, scene: SceneSpec, assets: Mapping[str, SceneAsset]
    ) -> None:
        """Objects as their collision hulls (posed over time by `on_step`), and the table."""
        for i, placed in enumerate(scene.objects):
            asset = assets[placed.asset]
            colour = OBJECT_COLOURS[i % len(OBJECT_COLOURS)]
            for k, (v, f) in enumerate(asset.hulls):
                self.rec.log(
                    f"world/objects/{placed.instance}/hull{k}",
                    rr.Mesh3D(vertex_positions=v, triangle_indices=f, vertex_colors=[colour] * len(v)),
                    static=True,
                )
        half = np.array([*(np.asarray(scene.cell.table_size_m) / 2), 0.005])
        self.rec.log(
            "world/table",
            rr.Boxes3D(
                centers=[[0, 0, scene.cell.table_top_z_m - 0.005]],
                half_sizes=[half],
                colors=[[140, 115, 90]],
                fill_mode="solid",
            ),
            static=True,
        )
        root = [
            b
            for b in range(model.nbody)
            if "ur10e/" in model.body(b).name or "floating/" in model.body(b).name
        ]
        self._robot_bodies = root
        self._objects = {placed.instance: model.body(placed.instance).id for placed in scene.objects}
        self.on_step(model, data)

    def start_attempt(
        self, attempt: int, observation: Mapping[str, np.ndarray], candidates: Sequence[Grasp]
    ) -> None:
        """The camera, its depth image and the fused cloud; the top candidates coloured by score."""
        self.rec.set_time("attempt", sequence=attempt)
        extr = np.asarray(observation[EXTRINSICS], np.float64)
        intr = np.asarray(observation[INTRINSICS], np.float64)
        depth = np.asarray(observation[DEPTH])
        self.rec.log("world/camera", rr.Transform3D(translation=extr[:3, 3], mat3x3=extr[:3, :3]))
        self.rec.log(
            "world/camera/image",
            rr.Pinhole(
                image_from_camera=intr,
                width=depth.shape[1],
                height=depth.shape[0],
                camera_xyz=rr.ViewCoordinates.RDF,
            ),
        )
        self.rec.log("world/camera/image/depth", rr.DepthImage(depth, meter=1.0))
        if CLOUD in observation:
            mask = np.asarray(observation.get(CLOUD_MASK, np.ones(len(observation[CLOUD]), bool)), bool)
            self.rec.log(
                "world/cloud",
                rr.Points3D(
                    np.asarray(observation[CLOUD])[mask], radii=CLOUD_RADIUS_M, colors=[[60, 160, 230]]
                ),
            )
        shown = list(candidates[:CANDIDATES_SHOWN])
        strips: list[np.ndarray] = []
        colours: list[tuple[int, int, int]] = []
        if shown:
            scores = [g.score for g in shown]
            for g in shown:
                wire = gripper_wireframe(g, self.gripper)
                strips.extend(wire)
                colours.extend([score_colour(g.score, min(scores), max(scores))] * len(wire))
        self.rec.log("world/candidates", rr.LineStrips3D(strips, colors=colours, radii=0.0005))

    def log_stages(self, stages: Sequence[PlanStage]) -> None:
        """Each stage of the plan (`policies.stages`) under world/stages/NAME: its grasps (grey, or
        green where the stage's change was kept and orange where it was not) and their paths."""
        for stage in stages:
            strips: list[np.ndarray] = []
            colours: list[tuple[int, int, int]] = []
            for i, grasp in enumerate(stage.grasps):
                wire = gripper_wireframe(grasp, self.gripper)
                colour = STAGE_COLOUR
                if stage.accepted is not None:
                    colour = ACCEPTED_COLOUR if stage.accepted[i] else REJECTED_COLOUR
                strips.extend(wire)
                colours.extend([colour] * len(wire))
            self.rec.log(f"world/stages/{stage.name}", rr.LineStrips3D(strips, colors=colours, radii=0.0004))
            if stage.paths_m is not None:
                self.rec.log(
                    f"world/stages/{stage.name}/paths",
                    rr.LineStrips3D(list(stage.paths_m), colors=[PATH_COLOUR], radii=0.0006),
                )

    def log_executed(self, grasp: Grasp) -> None:
        self.rec.log(
            "world/executed",
            rr.LineStrips3D(gripper_wireframe(grasp, self.gripper), colors=[[255, 255, 255]], radii=0.001),
        )

    def on_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Object poses, the robot's links as a skeleton, and the contacts, at this sim time."""
        self.rec.set_time("sim_time", duration=float(data.time))
        for instance, body in self._objects.items():
            quat = np.asarray(data.xquat[body])
            self.rec.log(
                f"world/objects/{instance}",
                rr.Transform3D(translation=data.xpos[body], quaternion=rr.Quaternion(xyzw=np.roll(quat, -1))),
            )
        if self._robot_bodies:
            self.rec.log(
                "world/robot", rr.Points3D(data.xpos[self._robot_bodies], radii=0.01, colors=[[90, 90, 90]])
            )
        if data.ncon:
            points = np.array([data.contact[i].pos for i in range(data.ncon)])
            self.rec.log("world/contacts", rr.Points3D(points, radii=0.003, colors=[[255, 40, 40]]))

    def log_outcome(self, attempt: int, outcome: GraspOutcome) -> None:
        level = rr.TextLogLevel.INFO if outcome.success else rr.TextLogLevel.WARN
        text = f"attempt {attempt}: {outcome.cause.value}" + (
            f" ({outcome.detail})" if outcome.detail else ""
        )
        self.rec.log("log", rr.TextLog(text, level=level))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
