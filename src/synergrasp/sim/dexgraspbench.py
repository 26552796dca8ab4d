"""The DexGraspBench physics protocol (BODex, ICRA 2025; JYChen18/DexGraspBench, ``fc_mocap`` evaluation), so
that our verdicts line up with the benchmark dexterous-grasp papers report.

The benchmark's scene, as its ``MjHO`` builds it, here on our physics scene (:func:`~synergrasp.sim.scene.physics_scene`)
with the same numbers:

* time step 4 ms, implicit-fast integration, elliptic cones, ``impratio`` 10, no-slip solver 2 iterations, no
  gravity;
* every contact Coulomb friction 0.6 and torsional friction 0.02 (condim 4); hand geoms ``solimp`` (0.5, 0.99,
  0.0001) and ``solref`` (0.005, 1) (stiff fingers), object geoms MuJoCo's defaults, mixed by MuJoCo as usual;
* the object a free body of 0.1 kg; the hand's root held by a weld (MuJoCo's default ``solref`` and ``solimp``) to a
  mocap body that moves it.

One grasp: its *pregrasp*, *grasp* and *squeeze* postures (root pose and joints each, the posture columns of a
:class:`~synergrasp.grasp.record.GraspSet`). For
each of the 6 directions -x, +x, -y, +y, -z, +z (world = object frame): reset to the pregrasp (servo targets too);
move the mocap and the servo targets linearly (slerp for the orientation) to the grasp in 10 increments of 10 steps
(0.4 s), then to the squeeze the same way; push the object with a force of 10 m/s^2 x its mass along the direction
for 2 s, checking every 0.2 s. The grasp fails when the object is more than 5 cm or 15 degrees from its pose at the
reset, or when the hand penetrates the object (or itself) deeper than 1 cm at the pregrasp; it stops at the first
direction that fails. The angle is the benchmark's: ``2 arccos(w)`` of the relative quaternion ``q_end q_start^-1``.
The pregrasp -> grasp -> squeeze run is the same before every direction, so it runs once and each direction starts
from its saved end state (the same numbers as six runs; 3,200 steps instead of 4,200 for a grasp that holds).

Our own grasps have one posture; :func:`derived_postures` makes the other two the way our default execution does
(:class:`~synergrasp.sim.options.ExecutionOptions`): the pregrasp backed off ``retreat`` along the approach axis and
opened by ``opening``, the squeeze ``closing`` past the grasp in each closing coordinate.

What we measure beside the verdict (the benchmark's ``eval`` record): the object's displacement [m] and rotation
[deg] at the end, and at the grasp posture the deepest hand-object penetration [m] and the number of hand bodies
within 2 mm of the object (the benchmark counts the bodies its hand config lists; we count every body of the hand).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from synergrasp._validation import check_int
from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.record import GraspSet
from synergrasp.objects.base import GraspObject
from synergrasp.parallel import run_tasks
from synergrasp.robots.hand_closing import closing_directions
from synergrasp.robots.model import RobotModel
from synergrasp.sim.execute import approach_direction
from synergrasp.sim.options import BENCHMARK_SQUEEZE, ExecutionOptions
from synergrasp.sim.scene import contacts_between, physics_scene
from synergrasp.sim.validate import check_joint_names, without_physics

FORCE_DIRECTIONS = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], dtype=np.float64)
"""(6, 3) the benchmark's external force directions, in its order: -x, +x, -y, +y, -z, +z (world = object frame)."""


@dataclass(frozen=True)
class DexGraspBenchOptions:
    """The benchmark's settings (its ``config/task/eval.yaml`` and ``MjHO``); change them only to study them.

    Attributes:
        mass: object mass [kg].
        friction: sliding and torsional friction of every contact [-, m].
        acceleration: the external force per kg of object [m/s^2] (10 x mass newtons).
        timestep: [s].
        noslip_iterations: MuJoCo's no-slip solver iterations.
        increments: steps of each linear move (pregrasp -> grasp, grasp -> squeeze).
        increment_steps: physics steps per increment.
        checks: pose checks under each force direction.
        check_steps: physics steps between checks.
        max_translation: [m] largest object displacement from its start pose.
        max_angle: [deg] largest object rotation from its start pose.
        max_penetration: [m] deepest hand-object or hand-hand penetration allowed at the pregrasp.
        contact_distance: [m] a hand body within this of the object counts as a contact (reported).
        contact_margin: [m] MuJoCo contact margin of the object for the grasp-posture measures.
        hand_solimp, hand_solref: MuJoCo impedance and reference of every hand geom.
    """

    mass: float = 0.1
    friction: tuple[float, float] = (0.6, 0.02)
    acceleration: float = 10.0
    timestep: float = 0.004
    noslip_iterations: int = 2
    increments: int = 10
    increment_steps: int = 10
    checks: int = 10
    check_steps: int = 50
    max_translation: float = 0.05
    max_angle: float = 15.0
    max_penetration: float = 0.01
    contact_distance: float = 0.002
    contact_margin: float = 0.01
    hand_solimp: tuple[float, float, float] = (0.5, 0.99, 0.0001)
    hand_solref: tuple[float, float] = (0.005, 1.0)

    def attrs(self) -> dict[str, float | int]:
        """The settings as file attributes (prefixed ``sim_``, as every physics test's)."""
        return {"sim_protocol": "dexgraspbench", "sim_mass": self.mass, "sim_friction": self.friction[0],
                "sim_torsional_friction": self.friction[1], "sim_acceleration": self.acceleration,
                "sim_timestep": self.timestep, "sim_noslip_iterations": self.noslip_iterations,
                "sim_max_translation": self.max_translation, "sim_max_angle": self.max_angle,
                "sim_max_start_penetration": self.max_penetration}


def derived_postures(hand: RobotModel, grasps: GraspSet, execution: ExecutionOptions | None = None) -> GraspSet:
    """``grasps`` (which have only their grasp posture) with a pregrasp and a squeeze as our execution makes them
    (see the module docstring): the pregrasp backed off ``retreat`` [m] along the approach axis and opened by
    ``opening`` [rad], the squeeze ``closing`` [rad] past the grasp, at the grasp's root pose."""
    execution = execution or ExecutionOptions()
    direction = closing_directions(hand)
    actuated = hand.actuated_from_joints(grasps.joints)
    approach = np.einsum("nij,nj->ni", grasps.rotation, approach_direction(hand, grasps.joints))
    return replace(grasps, pregrasp_position=grasps.position - execution.retreat * approach,
                   pregrasp_rotation=grasps.rotation,
                   pregrasp_joints=hand.joints_from_actuated(hand.clip_actuated(actuated - execution.opening * direction)),
                   squeeze_position=grasps.position, squeeze_rotation=grasps.rotation,
                   squeeze_joints=hand.joints_from_actuated(hand.clip_actuated(actuated + execution.closing * direction)))


@dataclass(frozen=True)
class BenchmarkResult:
    """The benchmark's verdict and measures of N grasps.

    Attributes:
        success: (N,) bool, held under all 6 forces.
        translation: (N,) [m] the object's displacement from its start pose at the end of the last run.
        angle: (N,) [deg] its rotation, the benchmark's way.
        penetration: (N,) [m] deepest hand-object penetration at the grasp posture (>= 0).
        contacts: (N,) int, hand bodies within ``contact_distance`` of the object at the grasp posture.
        start_penetration: (N,) [m] deepest hand-object or hand-hand penetration at the pregrasp (>= 0).
        seconds: wall-clock time [s].
    """

    success: np.ndarray
    translation: np.ndarray
    angle: np.ndarray
    penetration: np.ndarray
    contacts: np.ndarray
    start_penetration: np.ndarray
    seconds: float = 0.0

    def __len__(self) -> int:
        return len(self.success)


def _quaternion_angle(start: np.ndarray, end: np.ndarray) -> float:
    """[deg] the benchmark's rotation angle ``2 arccos(w)`` of ``q_end q_start^-1`` (w clipped at 1, not at -1)."""
    w0, v0 = start[0], -start[1:]
    w = end[0] * w0 - np.dot(end[1:], v0)
    return float(np.degrees(2.0 * np.arccos(min(w, 1.0))))


class BenchmarkTester:
    """One compiled benchmark scene of a hand and an object, reused for many grasps (see the module docstring)."""

    def __init__(self, hand: RobotModel, obj: GraspObject, options: DexGraspBenchOptions | None = None):
        self.options = o = options or DexGraspBenchOptions()
        self.scene = scene = physics_scene(hand, obj, friction=o.friction[0], mass=o.mass, condim=4,
                                           timestep=o.timestep, noslip_iterations=o.noslip_iterations,
                                           torque_switch=())
        model = scene.model
        defaults = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
        model.geom_friction[:] = [o.friction[0], o.friction[1], defaults.geom_friction[0, 2]]
        model.geom_condim[:] = 4
        model.geom_priority[:] = 0
        model.geom_solref[scene.hand_geoms] = o.hand_solref
        model.geom_solimp[scene.hand_geoms, :3] = o.hand_solimp
        model.geom_solref[scene.object_geoms] = defaults.geom_solref[0]
        model.geom_solimp[scene.object_geoms] = defaults.geom_solimp[0]
        model.eq_solref[scene.weld] = defaults.geom_solref[0]  # MuJoCo's default (0.02, 1), the benchmark's weld
        model.eq_solimp[scene.weld] = defaults.geom_solimp[0]
        self.data = mujoco.MjData(model)

    def _reset(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> None:
        scene, data = self.scene, self.data
        mujoco.mj_resetData(scene.model, data)
        scene.set_base(data, position, rotation)
        scene.set_joints(data, joints)
        scene.set_servo_targets(data, scene.hand.actuated_from_joints(joints))
        mujoco.mj_forward(scene.model, data)

    def _deepest(self, geoms_a: np.ndarray, geoms_b: np.ndarray) -> float:
        data = self.data
        between = contacts_between(data, geoms_a, geoms_b)
        return float(max([0.0, *(-data.contact.dist[:data.ncon][between])]))

    def _move(self, start: tuple[np.ndarray, np.ndarray, np.ndarray], end: tuple[np.ndarray, np.ndarray, np.ndarray]
              ) -> None:
        """Mocap and servo targets linearly from posture ``start`` to ``end`` (position, rotation, joints)."""
        scene, data, o = self.scene, self.data, self.options
        hand = scene.hand
        slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([start[1], end[1]])))
        fractions = np.linspace(0.0, 1.0, o.increments + 1)[1:]
        quats = slerp(fractions).as_quat(scalar_first=True)
        a0, a1 = hand.actuated_from_joints(start[2]), hand.actuated_from_joints(end[2])
        for fraction, quat in zip(fractions, quats):
            data.mocap_pos[scene.mocap] = start[0] + fraction * (end[0] - start[0])
            data.mocap_quat[scene.mocap] = quat
            scene.set_servo_targets(data, a0 + fraction * (a1 - a0))
            mujoco.mj_forward(scene.model, data)
            mujoco.mj_step(scene.model, data, nstep=o.increment_steps)

    def _object_pose(self) -> np.ndarray:
        address = self.scene.object_qpos
        return self.data.qpos[address:address + 7].copy()

    def measures_at_grasp(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> tuple[float, int]:
        """Deepest hand-object penetration [m] and hand bodies within ``contact_distance`` of the object, with the
        hand at the grasp posture (the object's contact margin widened to ``contact_margin`` meanwhile)."""
        model, o = self.scene.model, self.options
        model.geom_margin[self.scene.object_geoms] = o.contact_margin
        model.geom_gap[self.scene.object_geoms] = o.contact_margin
        try:
            self._reset(position, rotation, joints)
            data = self.data
            between = np.flatnonzero(contacts_between(data, self.scene.hand_geoms, self.scene.object_geoms))
            distance = data.contact.dist[between]
            depth = float(max([0.0, *(-distance)]))
            pairs = data.contact.geom[between]
            hand_side = np.where(np.isin(pairs[:, 0], self.scene.hand_geoms), pairs[:, 0], pairs[:, 1])
            touching = set(model.geom_bodyid[hand_side[np.abs(distance) < o.contact_distance]].tolist())
        finally:
            model.geom_margin[self.scene.object_geoms] = 0.0
            model.geom_gap[self.scene.object_geoms] = 0.0
        return depth, len(touching)

    def run(self, grasps: GraspSet, index: int) -> tuple[bool, float, float, float]:
        """The verdict of grasp ``index`` of ``grasps`` (with postures): held, displacement [m], angle [deg], pregrasp
        penetration [m] (a pregrasp deeper than ``max_penetration`` is not run: held False, infinite errors)."""
        o, scene, data = self.options, self.scene, self.data
        pregrasp, grasp, squeeze = (tuple(getattr(grasps, f"{prefix}{part}")[index]
                                          for part in ("position", "rotation", "joints"))
                                    for prefix in ("pregrasp_", "", "squeeze_"))
        self._reset(*pregrasp)
        start_penetration = max(self._deepest(self.scene.hand_geoms, self.scene.object_geoms),
                                self._deepest(self.scene.hand_geoms, self.scene.hand_geoms))
        if start_penetration > o.max_penetration:
            return False, np.inf, np.inf, start_penetration
        start = self._object_pose()
        force = o.acceleration * float(scene.model.body_mass[scene.object_body])
        # The benchmark re-runs pregrasp -> grasp -> squeeze before every direction; that run is the same every time
        # (the same start, the same targets, no force yet), so it is run once and its end state restored.
        self._move(pregrasp, grasp)
        self._move(grasp, squeeze)
        model, kind = scene.model, mujoco.mjtState.mjSTATE_INTEGRATION
        squeezed = np.empty(mujoco.mj_stateSize(model, kind))
        mujoco.mj_getState(model, data, squeezed, kind)
        held, translation, angle = True, 0.0, 0.0
        for direction in FORCE_DIRECTIONS:
            mujoco.mj_setState(model, data, squeezed, kind)
            data.xfrc_applied[scene.object_body, :3] = force * direction
            for _ in range(o.checks):
                mujoco.mj_step(scene.model, data, nstep=o.check_steps)
                pose = self._object_pose()
                translation = float(np.linalg.norm(pose[:3] - start[:3]))
                angle = _quaternion_angle(start[3:], pose[3:])
                held = translation < o.max_translation and angle < o.max_angle
                if not held:
                    break
            data.xfrc_applied[scene.object_body] = 0.0
            if not held:
                break
        return held, translation, angle, start_penetration


def _run_rows(tester: BenchmarkTester, grasps: GraspSet) -> dict[str, np.ndarray]:
    verdicts = [tester.run(grasps, i) for i in range(len(grasps))]
    measures = [tester.measures_at_grasp(grasps.position[i], grasps.rotation[i], grasps.joints[i])
                for i in range(len(grasps))]
    return {
        "success": np.array([v[0] for v in verdicts], dtype=bool),
        "translation": np.array([v[1] for v in verdicts], dtype=np.float64),
        "angle": np.array([v[2] for v in verdicts], dtype=np.float64),
        "start_penetration": np.array([v[3] for v in verdicts], dtype=np.float64),
        "penetration": np.array([m[0] for m in measures], dtype=np.float64),
        "contacts": np.array([m[1] for m in measures], dtype=np.int64),
    }


def benchmark_grasps(hand: RobotModel, obj: GraspObject, grasps: GraspSet, *,
                     options: DexGraspBenchOptions | None = None, workers: int | None = None, chunk: int = 4,
                     progress: Callable[[int, int], None] | None = None) -> BenchmarkResult:
    """The benchmark's verdict and measures of every grasp of ``grasps``, at their pregrasp and squeeze postures
    (InvalidParameterError without them; one compiled scene per process;
    ``workers`` > 1 splits the grasps over processes, ``chunk`` grasps per task)."""
    options = options or DexGraspBenchOptions()
    chunk = check_int("chunk", chunk, minimum=1)
    if grasps.pregrasp_position is None:
        raise InvalidParameterError("The grasps must have pregrasp and squeeze postures (derived_postures makes "
                                    "them). Got a set without them instead.")
    total = len(grasps)
    start = time.perf_counter()
    done = 0

    def count(index: int, part: dict[str, np.ndarray]) -> None:
        nonlocal done
        done += len(part["success"])
        if progress is not None:
            progress(done, total)

    parts = run_tasks(_run_rows, [(grasps.select(slice(low, low + chunk)),) for low in range(0, total, chunk)],
                      workers=workers, setup=BenchmarkTester, setup_args=(hand, obj, options), on_result=count)
    merged = {name: np.concatenate([part[name] for part in parts]) if parts else np.zeros(0, dtype=dtype)
              for name, dtype in (("success", bool), ("translation", float), ("angle", float),
                                  ("start_penetration", float), ("penetration", float), ("contacts", np.int64))}
    return BenchmarkResult(seconds=time.perf_counter() - start, **merged)


def benchmark_postures(hand: RobotModel, grasps: GraspSet) -> GraspSet:
    """``grasps`` with the pregrasp and squeeze postures we give the benchmark (replacing any it had): the grasp
    opened and closed by :data:`~synergrasp.sim.options.BENCHMARK_SQUEEZE` [rad] in its closing coordinates, the
    root pose kept. ``generate`` and ``synthesize`` write these, and ``export`` hands them to the benchmark."""
    return derived_postures(hand, grasps, ExecutionOptions(retreat=0.0, opening=BENCHMARK_SQUEEZE,
                                                           closing=BENCHMARK_SQUEEZE))


def with_postures(grasps: GraspSet, hand: RobotModel) -> tuple[GraspSet, bool]:
    """``grasps`` with pregrasp and squeeze postures: its own (True) or :func:`benchmark_postures` (False)."""
    if grasps.pregrasp_position is not None:
        return grasps, True
    return benchmark_postures(hand, grasps), False


def benchmark_grasp_set(grasps: GraspSet, hand: RobotModel, obj: GraspObject, *,
                        options: DexGraspBenchOptions | None = None, workers: int | None = None,
                        progress: Callable[[int, int], None] | None = None) -> tuple[GraspSet, BenchmarkResult]:
    """:func:`benchmark_grasps` of every row of a grasp set, at its stored pregrasp and squeeze postures (a set read
    from the benchmark's records has them) or at derived ones (the grasp opened and closed by
    :data:`~synergrasp.sim.options.BENCHMARK_SQUEEZE` in its closing coordinates, the root pose kept); returns the set with its ``success`` column, the measures as extra columns ``sim_translation`` [m],
    ``sim_angle`` [deg], ``sim_penetration`` [m], ``sim_contacts``, and the settings in its attrs (an earlier
    physics test's are replaced)."""
    options = options or DexGraspBenchOptions()
    check_joint_names(grasps, hand)
    posed, stored = with_postures(grasps, hand)
    result = benchmark_grasps(hand, obj, posed, options=options, workers=workers, progress=progress)
    fresh = without_physics(grasps)
    measures = {"sim_translation": result.translation, "sim_angle": result.angle,
                "sim_penetration": result.penetration, "sim_contacts": result.contacts}
    attrs = {**options.attrs(), "sim_postures": "stored" if stored else
             f"derived: grasp -+ {BENCHMARK_SQUEEZE:g} rad in the closing coordinates"}
    return replace(fresh, success=result.success, extra={**fresh.extra, **measures},
                   attrs={**fresh.attrs, **attrs}), result
