"""Physics validation of grasps: execute each grasp in MuJoCo, then shake it with gravity from 6 directions.

The test (as in DexGraspNet): after the hand has closed (:func:`synergrasp.sim.execute.execute_grasp`, zero gravity),
the closed state is saved; for each of the 6 directions +x, -x, +y, -y, +z, -z of the object frame (the world
frame of the scene), the state is restored and gravity of ``gravity`` [m/s^2] along that direction acts for
``test_time`` [s] while the base stays welded. A grasp succeeds when, in every direction, the object's pose relative
to the hand root stays within ``max_translation`` [m] and ``max_rotation`` [rad] of its pose after closing
(checked every ``check_interval``). By default the test stops at the first direction that fails.

The lift test (``ValidationOptions.test = "lift"``, ``validate --protocol lift``): the object stands on a table, a
floor at its lowest point (object z up), under gravity -z from the start; the hand executes the grasp, then its
mocap rises by ``lift_height`` in 0.6 s and holds 1 s; the grasp succeeds when the object's pose relative to the hand
stays within the same tolerances throughout (:meth:`GraspTester.lift_test`).

Physics defaults (:mod:`synergrasp.sim.options`, used by :mod:`synergrasp.sim.scene` and :mod:`synergrasp.sim.execute`):
object density ``DEFAULT_DENSITY``, Coulomb friction ``DEFAULT_FRICTION`` (the one the exact checks assume) in every
hand-object contact, condim ``DEFAULT_CONDIM`` (torsional friction), the object's
contacts as stiff as the time step allows, MuJoCo's no-slip solver on (soft contacts otherwise creep), no floor, hand
bodies gravity-compensated; the object is held at its start pose while the hand approaches and closes to the grasp,
then released, squeezed and let settle in the hand; the Barrett's joints are then locked (worm-gear drives are not
back-drivable).

One compiled model per process; ``mj_resetData`` between grasps; ``workers`` > 1 splits the grasps over processes.
Ctrl-C (or SIGTERM) raises :class:`ValidationInterrupted` with the verdicts of the grasps finished; a grasp set
written from them marks the rows tested (:data:`TESTED_COLUMN`), and :func:`resumable_rows` gives the others to a
second run of the same settings.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace

import mujoco
import numpy as np

from synergrasp._validation import as_grasp_batch, check_int
from synergrasp.digest import code_version
from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.record import INTERRUPTED_ATTR, PHYSICS_PREFIX, TESTED_COLUMN, GraspSet, differing_attrs
from synergrasp.objects.base import GraspObject
from synergrasp.parallel import run_tasks
from synergrasp.robots.model import RobotModel
from synergrasp.sim.execute import Execution, execute_grasp
from synergrasp.sim.options import ValidationOptions
from synergrasp.sim.scene import PhysicsScene, contacts_between, physics_scene
from synergrasp.spatial import rotation_angle

class ValidationInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) during a validation: ``partial`` is what the interrupted function would have returned,
    with the verdicts of the grasps finished (``ValidationResult.tested``); the others are untested. A caller that
    does not look for it sees the KeyboardInterrupt it is."""

    def __init__(self, partial: object):
        super().__init__()
        self.partial = partial


GRAVITY_DIRECTIONS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
"""(6, 3) unit directions of the gravity test, in the object frame: +x, -x, +y, -y, +z, -z."""


@dataclass(frozen=True)
class ValidationResult:
    """Per-grasp outcome of the physics test (N grasps).

    Attributes:
        success: (N,) bool, held in every gravity direction.
        held: (N, 6) bool, held in each of :data:`GRAVITY_DIRECTIONS` (False where not tested after a failure), or
            (N, 1) for the lift test.
        translation_error: (N,) largest displacement of the object relative to the hand over the tested
            directions [m] (measured from the pose after closing).
        rotation_error: (N,) largest rotation of the object relative to the hand [rad].
        start_penetration: (N,) deepest hand-object penetration in MuJoCo at the grasp pose [m].
        closing_shift: (N,) displacement of the object during approach and closing [m] (object frame).
        joints: (N, nj) hand joints after closing [rad].
        switched: (N, nswitch) bool, which TorqueSwitch clutches released.
        object_position: (N, 3) object origin after closing, in the initial object frame [m].
        object_rotation: (N, 3, 3) object orientation after closing, in the initial object frame.
        tested: (N,) bool, the grasps tested: all but those an interrupted run did not reach
            (:class:`ValidationInterrupted`; their verdict False, their measures NaN).
        seconds: wall-clock time of the whole validation [s].
    """

    success: np.ndarray
    held: np.ndarray
    start_penetration: np.ndarray
    translation_error: np.ndarray
    rotation_error: np.ndarray
    closing_shift: np.ndarray
    joints: np.ndarray
    switched: np.ndarray
    object_position: np.ndarray
    object_rotation: np.ndarray
    tested: np.ndarray
    seconds: float = 0.0

    def __len__(self) -> int:
        return len(self.success)

    @property
    def success_rate(self) -> float:
        """Fraction of grasps that held (NaN for no grasps)."""
        return float(np.mean(self.success)) if len(self.success) else float("nan")


def _relative_pose(scene: PhysicsScene, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """``T_root_object``: position (3,) [m] and rotation (3, 3) of the object in the hand root frame."""
    p_root, R_root = scene.root_pose(data)
    p_object, R_object = scene.object_pose(data)
    return R_root.T @ (p_object - p_root), R_root.T @ R_object


def _pose_error(reference: tuple[np.ndarray, np.ndarray], current: tuple[np.ndarray, np.ndarray]
                ) -> tuple[float, float]:
    """Translation [m] and rotation angle [rad] between two poses."""
    translation = float(np.linalg.norm(current[0] - reference[0]))
    return translation, float(rotation_angle(reference[1], current[1]))


class GraspTester:
    """One compiled physics scene and its data, reused for many grasps of one hand on one object.

    ``table``: the object stands on a table (a floor plane at its lowest point, object frame z up) under gravity
    (-z, during the execution as well): fingers closing below it meet the table, a push moves or tips it, and
    :meth:`lift_test` is the test that fits (None: a table for the options' ``"lift"`` test).
    """

    def __init__(self, hand: RobotModel, obj: GraspObject, options: ValidationOptions | None = None, *,
                 table: bool | None = None):
        self.options = options or ValidationOptions()
        table = self.options.test == "lift" if table is None else table
        o = self.options
        self.scene = physics_scene(hand, obj, friction=o.friction, density=o.density, mass=o.mass, condim=o.condim,
                                   noslip_iterations=o.noslip_iterations,
                                   floor=float(obj.aabb.lower[2]) if table else None)
        self.table = table
        self.data = mujoco.MjData(self.scene.model)
        self._state_kind = mujoco.mjtState.mjSTATE_INTEGRATION
        self._state = np.empty(mujoco.mj_stateSize(self.scene.model, self._state_kind))

    def execute(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray, *, close: bool = True
                ) -> Execution:
        """Execute one grasp (see :func:`execute_grasp`); ``data`` is left in the closed state."""
        gravity = self.scene.model.opt.gravity
        if self.table:
            gravity[:] = (0.0, 0.0, -self.options.gravity)
        try:
            return execute_grasp(self.scene, self.data, position, rotation, joints, self.options.execution,
                                 close=close)
        finally:
            gravity[:] = 0.0

    def gravity_test(self) -> tuple[np.ndarray, float, float]:
        """Test the current (closed) state under gravity from the 6 directions.

        Returns:
            held (6,) bool, largest translation error [m], largest rotation error [rad].
        """
        model, data, o = self.scene.model, self.data, self.options
        mujoco.mj_getState(model, data, self._state, self._state_kind)
        reference = _relative_pose(self.scene, data)
        steps = max(1, int(round(o.check_interval / model.opt.timestep)))
        checks = int(np.ceil(o.test_time / (steps * model.opt.timestep) - 1e-9))
        held = np.zeros(len(GRAVITY_DIRECTIONS), dtype=bool)
        worst = [0.0, 0.0]
        try:
            for k, direction in enumerate(GRAVITY_DIRECTIONS):
                mujoco.mj_setState(model, data, self._state, self._state_kind)
                model.opt.gravity[:] = o.gravity * direction
                held[k] = True
                for _ in range(checks):
                    mujoco.mj_step(model, data, nstep=steps)
                    translation, rotation = _pose_error(reference, _relative_pose(self.scene, data))
                    worst = [max(worst[0], translation), max(worst[1], rotation)]
                    if translation > o.max_translation or rotation > o.max_rotation:
                        held[k] = False
                        break
                if not held[k] and o.stop_at_failure:
                    break
        finally:
            model.opt.gravity[:] = 0.0
            mujoco.mj_setState(model, data, self._state, self._state_kind)
            mujoco.mj_forward(model, data)
        return held, worst[0], worst[1]

    def lift_test(self, height: float = 0.1, lift_time: float = 0.6, hold_time: float = 1.0) -> tuple[bool, float]:
        """Lift the current (closed) state by ``height`` [m] along +z in ``lift_time`` [s] under gravity -z, then
        hold for ``hold_time`` [s] (the paper-1 experiment's test, without the arm).

        Returns:
            held (the object's pose relative to the hand stayed within the tolerances of the options throughout),
            and the object's rise [m].
        """
        held, rise, _, _ = self._lift(height, lift_time, hold_time)
        return held, rise

    def _lift(self, height: float, lift_time: float = 0.6, hold_time: float = 1.0
              ) -> tuple[bool, float, float, float]:
        """:meth:`lift_test`, and the largest translation [m] and rotation [rad] of the object relative to the
        hand it saw."""
        model, data, o = self.scene.model, self.data, self.options
        reference = _relative_pose(self.scene, data)
        start = data.mocap_pos[self.scene.mocap].copy()
        object_start = data.xpos[self.scene.object_body, 2]
        steps = max(1, int(round(o.check_interval / model.opt.timestep)))
        lift_checks = max(1, int(np.ceil(lift_time / (steps * model.opt.timestep) - 1e-9)))
        checks = lift_checks + int(np.ceil(hold_time / (steps * model.opt.timestep) - 1e-9))
        model.opt.gravity[:] = (0.0, 0.0, -o.gravity)
        held, worst = True, [0.0, 0.0]
        try:
            for k in range(checks):
                fraction = min(1.0, (k + 1) / lift_checks)
                data.mocap_pos[self.scene.mocap] = start + (0.0, 0.0, height * fraction)
                mujoco.mj_step(model, data, nstep=steps)
                translation, rotation = _pose_error(reference, _relative_pose(self.scene, data))
                worst = [max(worst[0], translation), max(worst[1], rotation)]
                if translation > o.max_translation or rotation > o.max_rotation:
                    held = False
                    break
        finally:
            model.opt.gravity[:] = 0.0
        return held, float(data.xpos[self.scene.object_body, 2] - object_start), worst[0], worst[1]

    def start_penetration(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> float:
        """Deepest hand-object penetration [m] (>= 0) with the hand exactly at the grasp pose."""
        scene, data = self.scene, self.data
        mujoco.mj_resetData(scene.model, data)
        scene.set_base(data, position, rotation)
        scene.set_joints(data, joints)
        mujoco.mj_forward(scene.model, data)
        hand_object = contacts_between(data, scene.hand_geoms, scene.object_geoms)
        return float(max([0.0, *(-data.contact.dist[:data.ncon][hand_object])]))

    def run(self, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray, *, close: bool = True
            ) -> tuple[Execution, np.ndarray, float, float, float]:
        """Execute and test one grasp.

        Returns:
            execution, held (6,) for the gravity test (one per direction) or (1,) for the lift, translation error
            [m], rotation error [rad], start penetration [m]; a grasp deeper than ``max_start_penetration`` is not
            run (held all False, errors infinite; its execution is the grasp's own joints, no clutch released and
            the object at its start pose).
        """
        penetration = self.start_penetration(position, rotation, joints)
        if penetration > self.options.max_start_penetration:
            unrun = Execution(np.array(joints, dtype=np.float64), np.zeros(len(self.scene.switches), dtype=bool),
                              np.zeros(3), np.eye(3))
            return unrun, np.zeros(self.test_count, dtype=bool), np.inf, np.inf, penetration
        execution = self.execute(position, rotation, joints, close=close)
        if self.options.test == "lift":
            held, _, translation, rotation_error = self._lift(self.options.lift_height)
            return execution, np.array([held]), translation, rotation_error, penetration
        return (execution, *self.gravity_test(), penetration)

    @property
    def test_count(self) -> int:
        """Verdicts per grasp: 6 gravity directions, or 1 lift."""
        return 1 if self.options.test == "lift" else len(GRAVITY_DIRECTIONS)


# --- batches over processes ---------------------------------------------------------------------------------

def _run_rows(tester: GraspTester, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray
              ) -> dict[str, np.ndarray]:
    rows = [tester.run(position[i], rotation[i], joints[i]) for i in range(len(position))]
    return {
        "held": np.array([r[1] for r in rows], dtype=bool).reshape(len(rows), tester.test_count),
        "translation_error": np.array([r[2] for r in rows]),
        "rotation_error": np.array([r[3] for r in rows]),
        "start_penetration": np.array([r[4] for r in rows]),
        "joints": np.array([r[0].joints for r in rows]).reshape(len(rows), -1),
        "switched": np.array([r[0].switched for r in rows], dtype=bool).reshape(len(rows), -1),
        "object_position": np.array([r[0].object_position for r in rows]).reshape(len(rows), 3),
        "object_rotation": np.array([r[0].object_rotation for r in rows]).reshape(len(rows), 3, 3),
    }


def validate_grasps(
    hand: RobotModel,
    obj: GraspObject,
    position: np.ndarray,
    rotation: np.ndarray,
    joints: np.ndarray,
    *,
    options: ValidationOptions | None = None,
    workers: int | None = None,
    chunk: int = 4,
    progress: Callable[[int, int], None] | None = None,
) -> ValidationResult:
    """Execute and gravity-test N grasps of ``hand`` on ``obj`` in MuJoCo.

    Args:
        hand: the hand.
        obj: the object (its frame is the grasps' frame).
        position: (N, 3) grasp ``p_object_root`` [m].
        rotation: (N, 3, 3) grasp ``R_object_root``.
        joints: (N, nj) grasp joints [rad].
        options: physics and test settings (default :class:`ValidationOptions`()).
        workers: processes (None: all cores; 1 runs here; one compiled model per process either way).
        chunk: grasps per task sent to a worker process.
        progress: called as ``progress(done, total)`` after every chunk.
    """
    options = options or ValidationOptions()
    position, rotation, joints = as_grasp_batch(position, rotation, joints, hand.nj)
    chunk = check_int("chunk", chunk, minimum=1)
    total = len(position)
    start = time.perf_counter()
    bounds = [(i, min(i + chunk, total)) for i in range(0, total, chunk)]
    progressed = 0
    finished: dict[int, dict[str, np.ndarray]] = {}

    def count(index: int, part: dict[str, np.ndarray]) -> None:
        nonlocal progressed
        finished[index] = part
        progressed += len(part["held"])
        if progress is not None:
            progress(progressed, total)

    interrupted = False
    try:
        run_tasks(_run_rows, [(position[low:high], rotation[low:high], joints[low:high]) for low, high in bounds],
                  workers=workers, setup=GraspTester, setup_args=(hand, obj, options), on_result=count)
    except KeyboardInterrupt:
        interrupted = True
    columns = {"held": ((1 if options.test == "lift" else len(GRAVITY_DIRECTIONS),), False),
               "translation_error": ((), np.nan), "rotation_error": ((), np.nan), "start_penetration": ((), np.nan),
               "joints": ((hand.nj,), np.nan), "switched": ((len(hand.clutch_couplings),), False),
               "object_position": ((3,), np.nan), "object_rotation": ((3, 3), np.nan)}
    merged = {name: np.concatenate([finished[i][name] if i in finished else np.full((high - low, *shape), fill)
                                    for i, (low, high) in enumerate(bounds)])
              if bounds else np.full((0, *shape), fill) for name, (shape, fill) in columns.items()}
    tested = np.concatenate([np.full(high - low, i in finished) for i, (low, high) in enumerate(bounds)]) \
        if bounds else np.zeros(0, dtype=bool)
    result = ValidationResult(
        success=merged["held"].all(axis=1) & tested,
        closing_shift=np.linalg.norm(merged["object_position"], axis=1),
        tested=tested,
        seconds=time.perf_counter() - start,
        **merged,
    )
    if interrupted:
        raise ValidationInterrupted(result)
    return result


def check_joint_names(grasps: GraspSet, hand: RobotModel) -> None:
    """InvalidParameterError unless the set's joints are the hand's, in its order."""
    if tuple(grasps.joint_names) != tuple(hand.joint_names):
        raise InvalidParameterError(
            f"The grasp set's joint names must be those of hand {hand.name!r} {hand.joint_names}. "
            f"Got {grasps.joint_names} instead."
        )


def without_physics(grasps: GraspSet) -> GraspSet:
    """``grasps`` without the ``success`` column and the attributes and extra columns of an earlier physics test."""
    return replace(grasps, success=None,
                   attrs={k: v for k, v in grasps.attrs.items() if not k.startswith(PHYSICS_PREFIX)},
                   extra={k: v for k, v in grasps.extra.items() if not k.startswith(PHYSICS_PREFIX)})


_DERIVED_SETTINGS = {"test", "mass", "density", "lift_height", "execution"}
"""The :class:`ValidationOptions` fields :func:`physics_attrs` records in a form of their own (``sim_protocol``, one
of ``sim_mass`` and ``sim_density``, ``sim_lift_height`` for the lift only) or field by field (the execution's)."""


def physics_attrs(hand: RobotModel, options: ValidationOptions) -> dict[str, object]:
    """The attributes a validation of ``hand``'s grasps with ``options`` records in the grasp set (see
    :func:`validate_grasp_set`): every setting that decides a verdict, as ``sim_<field>`` (an execution field
    without a name of its own there as ``sim_execution_<field>``), and the code version, which a resumed validation
    must share."""
    execution = options.execution
    named_execution = {"hold_object": execution.hold_object, "squeeze_held": execution.squeeze_held,
                       "retreat": execution.retreat, "opening": execution.opening,
                       "lock": execution.lock if execution.lock is not None else not hand.backdrivable}
    return {
        "sim_protocol": "lift" if options.test == "lift" else "synergrasp",
        **({"sim_lift_height": options.lift_height} if options.test == "lift" else {}),
        "sim_mass" if options.mass is not None else "sim_density":
            options.mass if options.mass is not None else options.density,
        **{f"sim_{f.name}": getattr(options, f.name) for f in fields(options) if f.name not in _DERIVED_SETTINGS},
        **{f"sim_{name}": value for name, value in named_execution.items()},
        **{f"sim_execution_{f.name}": getattr(execution, f.name) for f in fields(execution)
           if f.name not in named_execution},
        "sim_code_version": code_version(),
    }


def resumable_rows(grasps: GraspSet, hand: RobotModel, options: ValidationOptions) -> np.ndarray | None:
    """The rows of ``grasps`` an interrupted validation with these settings did not test (``TESTED_COLUMN``), or
    None when its verdicts are not those of an interrupted validation of the same settings (every row is tested)."""
    tested = grasps.extra.get(TESTED_COLUMN)
    if not grasps.attrs.get(INTERRUPTED_ATTR) or tested is None or grasps.success is None:
        return None
    if differing_attrs(grasps, physics_attrs(hand, options)):  # sim_protocol, sim_mass / sim_density tell the tests
        return None
    return np.flatnonzero(~np.asarray(tested, dtype=bool))


def with_verdicts(grasps: GraspSet, rows: np.ndarray, validated: GraspSet) -> GraspSet:
    """``grasps`` (an interrupted validation's set) with the verdicts ``validated`` gives its ``rows``: those
    rows tested now where ``validated`` tested them, the ``TESTED_COLUMN`` and ``INTERRUPTED_ATTR`` dropped once
    every row is."""
    success = np.array(grasps.success, dtype=bool)
    tested = np.array(grasps.extra[TESTED_COLUMN], dtype=bool)
    now = np.asarray(validated.extra.get(TESTED_COLUMN, np.ones(len(rows), dtype=bool)), dtype=bool)
    success[rows], tested[rows] = validated.success, now
    extra = {key: value for key, value in grasps.extra.items() if key != TESTED_COLUMN}
    if not tested.all():
        extra[TESTED_COLUMN] = tested
    return replace(grasps, success=success, extra=extra,
                   attrs={**validated.attrs, INTERRUPTED_ATTR: bool(not tested.all())})


def validate_grasp_set(grasps: GraspSet, hand: RobotModel, obj: GraspObject, *,
                       options: ValidationOptions | None = None, workers: int | None = None,
                       progress: Callable[[int, int], None] | None = None) -> tuple[GraspSet, ValidationResult]:
    """Validate every row of a grasp set; return the set with its ``success`` column (replaced) and the result.

    The physics settings are recorded in the set's attrs (:func:`physics_attrs`: ``sim_friction``, ``sim_density``
    or ``sim_mass``, ..., ``sim_execution_closing``, ..., ``sim_code_version``).
    """
    try:
        return validate_grasp_sets([grasps], hand, obj, options=options, workers=workers, progress=progress)[0]
    except ValidationInterrupted as stop:
        raise ValidationInterrupted(stop.partial[0]) from None


def validate_grasp_sets(sets: Sequence[GraspSet], hand: RobotModel, obj: GraspObject, *,
                        options: ValidationOptions | None = None, workers: int | None = None,
                        progress: Callable[[int, int], None] | None = None
                        ) -> list[tuple[GraspSet, ValidationResult]]:
    """:func:`validate_grasp_set` of several sets of one hand on one object in one run of the worker processes
    (each compiles the scene once for all of them); ``progress(done, total)`` counts the grasps of every set.
    The results' ``seconds`` is the whole run's."""
    options = options or ValidationOptions()
    for grasps in sets:
        check_joint_names(grasps, hand)
    if not sets:
        return []
    interrupted = False
    try:
        result = validate_grasps(hand, obj, np.concatenate([g.position for g in sets]),
                                 np.concatenate([g.rotation for g in sets]), np.concatenate([g.joints for g in sets]),
                                 options=options, workers=workers, progress=progress)
    except ValidationInterrupted as stop:
        result, interrupted = stop.partial, True
    attrs = physics_attrs(hand, options)
    out, low = [], 0
    for grasps in sets:
        rows = slice(low, low + len(grasps))
        low = rows.stop
        part = ValidationResult(**{f.name: getattr(result, f.name)[rows] for f in fields(ValidationResult)
                                   if f.name != "seconds"}, seconds=result.seconds)
        fresh = without_physics(grasps)
        extra = {**fresh.extra, TESTED_COLUMN: part.tested} if interrupted else fresh.extra
        out.append((replace(fresh, success=part.success, extra=extra,
                            attrs={**fresh.attrs, **attrs, INTERRUPTED_ATTR: interrupted}), part))
    if interrupted:
        raise ValidationInterrupted(out)
    return out
