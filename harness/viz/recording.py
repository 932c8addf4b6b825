"""rerun recordings of trials: the scene as geometry, what the camera saw, the decision and its result.

One `.rrd` file per scene (one job), written by the worker that ran it; `rerun FILE.rrd` (or
`graspbench view RUN`) opens it with the layout of `recording_blueprint`. Logged once (static): the
table, each object's mesh and its collision hulls (behind a toggle), the robot's visual meshes
(`robot_meshes`). Per attempt: the camera, its depth (and colour) image, the fused cloud, the top
candidates coloured by score, the plan's stages (`policies.stages`), the executed grasp drawn
thicker with its pre-grasp pose, and the outcome, whose cause colours the executed grasp. Over
simulated time: every body's pose, the contacts touching the robot with their normal-force
arrows, the grasp phases as events, and the held object's path in the gripper's frame (its slip).
Timelines: `attempt` (sequence) and `sim_time` (seconds). Nothing here runs unless a run records.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from harness.execution.outcome import Cause, GraspOutcome
from harness.scene.build import robot_handles
from harness.scene.spec import SceneAsset, SceneSpec
from harness.viz.outcome_text import outcome_text
from harness.viz.recording_blueprint import TIMELINE, hull_entity, scene_blueprint
from harness.viz.robot_contacts import robot_contacts
from harness.viz.robot_meshes import BodyMesh, robot_bodies
from harness.viz.wireframes import gripper_wireframe, score_colour
from policies.grasp import Grasp
from policies.gripper import GripperSpec
from policies.observation import CLOUD, CLOUD_MASK, DEPTH, EXTRINSICS, INTRINSICS
from policies.stages import PlanStage

APPLICATION_ID = "graspbench"
CANDIDATES_SHOWN = 10
CLOUD_RADIUS_M = 0.0015
# Contact normal-force arrows: metres of arrow per newton (50 N is 5 cm).
FORCE_ARROW_M_PER_N = 0.001
STAGE_COLOUR = (150, 150, 150)
ACCEPTED_COLOUR = (60, 220, 90)
REJECTED_COLOUR = (240, 150, 40)
PATH_COLOUR = (250, 230, 60)
PREGRASP_COLOUR = (120, 120, 200)
SUCCESS_COLOUR = (40, 200, 80)
FAILURE_COLOUR = (230, 50, 50)
OBJECT_COLOURS = ((217, 115, 64), (77, 140, 204), (115, 179, 89), (204, 179, 77), (153, 102, 179))


def _quaternion(wxyz: np.ndarray) -> rr.Quaternion:
    return rr.Quaternion(xyzw=np.roll(np.asarray(wxyz, np.float64), -1))


class SceneRecorder:
    """Writes one scene's recording; call the log_* methods as the job proceeds, then close()."""

    def __init__(
        self,
        path: Path,
        recording_id: str,
        gripper: GripperSpec,
        robot_meshes: Callable[[mujoco.MjModel], Sequence[BodyMesh]] | None = None,
        pregrasp_distance_m: float = 0.10,
    ) -> None:
        """`robot_meshes(model)` gives the robot's visual meshes (`robot_meshes.body_meshes`, which a
        worker caches across scenes); None draws the robot without them."""
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path, self.gripper = path, gripper
        self.robot_meshes, self.pregrasp_distance_m = robot_meshes, pregrasp_distance_m
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self.rec.save(str(path))
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._static_logged = False
        self._clock_s, self._clock_offset_s = 0.0, 0.0
        self._robot: list[tuple[int, str]] = []
        self._robot_ids: set[int] = set()
        self._objects: dict[str, int] = {}
        self._logged_objects: dict[str, list[str]] = {}
        self._tcp = -1
        self._executed: Grasp | None = None
        self._held: int | None = None
        self._slip_path: list[np.ndarray] = []

    def log_scene(
        self, model: mujoco.MjModel, data: mujoco.MjData, scene: SceneSpec, assets: Mapping[str, SceneAsset]
    ) -> None:
        """The scene as it is now: geometry logged once per recording (robot, table) or per object
        appearance, objects removed since the last call cleared, and the body ids of `model` (a
        clutter scene is recompiled after each removal, so ids change) for the poses."""
        self._set_clock(data)
        if not self._static_logged:
            self._log_static(model, scene)
            self._static_logged = True
        bodies = robot_bodies(model)
        self._robot_ids = set(bodies)
        self._robot = [(b, model.body(b).name.replace("/", "_")) for b in bodies]
        handles = robot_handles(scene)
        self._tcp = model.site(handles.gripper.tcp_site).id if handles is not None else -1
        present = {placed.instance: model.body(placed.instance).id for placed in scene.objects}
        for instance in sorted(set(self._objects) - set(present)):
            for entity in self._logged_objects[instance]:
                self.rec.log(entity, rr.Clear(recursive=False))
        for i, placed in enumerate(scene.objects):
            if placed.instance not in self._logged_objects:
                colour = OBJECT_COLOURS[i % len(OBJECT_COLOURS)]
                self._logged_objects[placed.instance] = self._log_object(
                    placed.instance, assets[placed.asset], colour
                )
        self._objects = present
        self._held = None
        self.on_step(model, data)

    def _set_clock(self, data: mujoco.MjData) -> None:
        """The recording's sim_time: the simulator's time, continued across the recompiles of a
        clutter scene (each starts its clock at 0 again), so attempts follow one another."""
        if float(data.time) + self._clock_offset_s < self._clock_s:
            self._clock_offset_s = self._clock_s - float(data.time)
        self._clock_s = float(data.time) + self._clock_offset_s
        self.rec.set_time(TIMELINE, duration=self._clock_s)

    def _log_static(self, model: mujoco.MjModel, scene: SceneSpec) -> None:
        cell = scene.cell
        self.rec.send_blueprint(
            scene_blueprint(cell.workspace_centre_m, cell.table_top_z_m, [o.instance for o in scene.objects])
        )
        half = np.array([*(np.asarray(cell.table_size_m) / 2), 0.005])
        self.rec.log(
            "world/table",
            rr.Boxes3D(
                centers=[[*cell.workspace_centre_m[:2], cell.table_top_z_m - 0.005]],
                half_sizes=[half],
                colors=[[140, 115, 90]],
                fill_mode="solid",
            ),
            static=True,
        )
        for mesh in self.robot_meshes(model) if self.robot_meshes else ():
            self.rec.log(
                f"world/robot/{mesh.entity}/mesh",
                rr.Mesh3D(
                    vertex_positions=mesh.vertices, triangle_indices=mesh.faces, albedo_factor=mesh.colour
                ),
                static=True,
            )

    def _log_object(self, instance: str, asset: SceneAsset, colour: tuple[int, int, int]) -> list[str]:
        """Log an object's mesh and hulls (temporal, so a removal can clear them); their entities."""
        root = f"world/objects/{instance}"
        entities = [root]
        faces = getattr(asset, "faces", None)
        if faces is not None:
            mesh = rr.Mesh3D(
                vertex_positions=asset.vertices, triangle_indices=faces, albedo_factor=[*colour, 255]
            )
            self.rec.log(f"{root}/mesh", mesh)
            entities.append(f"{root}/mesh")
        for k, (v, f) in enumerate(asset.hulls):
            hull = f"{hull_entity(instance)}/{k}"
            self.rec.log(
                hull, rr.Mesh3D(vertex_positions=v, triangle_indices=f, albedo_factor=[*colour, 160])
            )
            entities.append(hull)
        return entities

    def start_attempt(
        self,
        attempt: int,
        observation: Mapping[str, np.ndarray],
        candidates: Sequence[Grasp],
        rgb: np.ndarray | None = None,
    ) -> None:
        """The camera, its depth (and colour) image and the fused cloud; the top candidates by score."""
        self.rec.set_time("attempt", sequence=attempt)
        self._executed, self._held, self._slip_path = None, None, []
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
        if rgb is not None:
            self.rec.log("world/camera/image/rgb", rr.Image(rgb))
        if CLOUD in observation:
            mask = np.asarray(observation.get(CLOUD_MASK, np.ones(len(observation[CLOUD]), bool)), bool)
            cloud = np.asarray(observation[CLOUD])[mask]
            self.rec.log("world/cloud", rr.Points3D(cloud, radii=CLOUD_RADIUS_M, colors=[[60, 160, 230]]))
        shown = list(candidates[:CANDIDATES_SHOWN])
        strips: list[np.ndarray] = []
        colours: list[tuple[int, int, int]] = []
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
        """The executed grasp (thick, white until its outcome colours it) and its pre-grasp pose."""
        self._executed = grasp
        self.rec.log(
            "world/executed",
            rr.LineStrips3D(gripper_wireframe(grasp, self.gripper), colors=[[255, 255, 255]], radii=0.0015),
        )
        back = grasp.translation - self.pregrasp_distance_m * grasp.approach
        pregrasp = Grasp(back, grasp.rotation, grasp.width_m, grasp.depth_m, grasp.score)
        self.rec.log(
            "world/executed/pregrasp",
            rr.LineStrips3D(
                gripper_wireframe(pregrasp, self.gripper), colors=[PREGRASP_COLOUR], radii=0.0006
            ),
        )

    def on_phase(self, name: str, data: mujoco.MjData) -> None:
        """A grasp phase begins: an event on the time panel; from the lift on, the slip path."""
        self._set_clock(data)
        self.rec.log("phases", rr.TextLog(name, level=rr.TextLogLevel.DEBUG))
        if name == "lift" and self._tcp >= 0 and self._objects:
            tcp = np.asarray(data.site_xpos[self._tcp])
            self._held = min(self._objects.values(), key=lambda b: float(np.linalg.norm(data.xipos[b] - tcp)))

    def on_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Body poses, the robot's contacts with their normal forces, the slip path, at this time."""
        self._set_clock(data)
        for instance, body in self._objects.items():
            self.rec.log(
                f"world/objects/{instance}",
                rr.Transform3D(translation=data.xpos[body], quaternion=_quaternion(data.xquat[body])),
            )
        for body, entity in self._robot:
            self.rec.log(
                f"world/robot/{entity}",
                rr.Transform3D(translation=data.xpos[body], quaternion=_quaternion(data.xquat[body])),
            )
        self._log_contacts(model, data)
        if self._tcp >= 0:
            rotation = np.asarray(data.site_xmat[self._tcp]).reshape(3, 3)
            origin = np.asarray(data.site_xpos[self._tcp])
            self.rec.log("world/tcp", rr.Transform3D(translation=origin, mat3x3=rotation))
            if self._held is not None:
                self._slip_path.append((np.asarray(data.xipos[self._held]) - origin) @ rotation)
                self.rec.log(
                    "world/tcp/held_path",
                    rr.LineStrips3D([np.array(self._slip_path)], colors=[PATH_COLOUR], radii=0.0008),
                )

    def _log_contacts(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        points, forces = robot_contacts(model, data, self._robot_ids)
        self.rec.log("world/contacts", rr.Points3D(points, radii=0.002, colors=[[255, 40, 40]]))
        self.rec.log(
            "world/contacts/force",
            rr.Arrows3D(
                origins=points, vectors=forces * FORCE_ARROW_M_PER_N, colors=[[255, 120, 40]], radii=0.0008
            ),
        )

    def log_outcome(self, attempt: int, outcome: GraspOutcome) -> None:
        """The outcome as text (cause, detail, how the object moved in the hand) and as the colour
        of the executed grasp."""
        success = outcome.cause is Cause.SUCCESS
        text = outcome_text(attempt, outcome)
        self.rec.log("log", rr.TextLog(text, level=rr.TextLogLevel.INFO if success else rr.TextLogLevel.WARN))
        if self._executed is not None:
            colour = SUCCESS_COLOUR if success else FAILURE_COLOUR
            self.rec.log(
                "world/executed",
                rr.LineStrips3D(
                    gripper_wireframe(self._executed, self.gripper), colors=[colour], radii=0.0015
                ),
            )

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
