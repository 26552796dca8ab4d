"""The options of a physics run and their defaults, apart from MuJoCo: what the commands' help and the report text
quote (loading this module loads no MuJoCo). :mod:`synergrasp.sim.scene` builds the scenes,
:mod:`synergrasp.sim.execute` executes a grasp with :class:`ExecutionOptions`, :mod:`synergrasp.sim.validate`
tests it with :class:`ValidationOptions`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synergrasp._validation import check_choice, check_int, check_positive
from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.quality import DEFAULT_FRICTION  # the friction the exact checks assume is the one simulated

__all__ = ["DEFAULT_CONDIM", "DEFAULT_DENSITY", "DEFAULT_FRICTION", "DEFAULT_NOSLIP_ITERATIONS", "DEFAULT_TIMESTEP",
           "BENCHMARK_SQUEEZE", "ExecutionOptions", "PROTOCOLS", "TESTS", "ValidationOptions"]

MAX_TEST_TIME = 60.0
"""[s] the longest physics test per direction: an object held a minute is held."""
DEFAULT_DENSITY = 500.0
"""Object density of physics scenes [kg/m^3] (a light plastic or wood part: a 6 cm sphere weighs 57 g)."""

PROTOCOLS = ("synergrasp", "lift", "dexgraspbench")
"""The physics tests of ``validate``: ours, gravity from 6 directions, and the table-top lift
(:mod:`synergrasp.sim.validate`), and the DexGraspBench benchmark's (:mod:`synergrasp.sim.dexgraspbench`)."""

TESTS = ("gravity", "lift")
"""The tests of :class:`ValidationOptions` (its ``test``)."""

BENCHMARK_SQUEEZE = 0.2
"""[rad] how far the pregrasp opens and the squeeze closes each closing coordinate of a grasp that has only its grasp
posture, in the DexGraspBench protocol (BODex's postures are symmetric about the grasp in the same way; its
amounts come from its contact forces). The value is our execution's pre-grasp opening."""

DEFAULT_CONDIM = 4
"""Contact dimensionality of the object in physics scenes: sliding friction plus torsional friction."""

DEFAULT_TIMESTEP = 0.002
"""Physics time step [s]."""

DEFAULT_NOSLIP_ITERATIONS = 10
"""Iterations of MuJoCo's no-slip solver in physics scenes: without it, soft contacts creep tangentially under a
steady load even inside the friction cone (a held object slides slowly out of the hand)."""


@dataclass(frozen=True)
class ExecutionOptions:
    """How a grasp is executed (see the module docstring).

    Attributes:
        retreat: back-off of the pre-grasp along the approach axis [m].
        opening: opening of each closing actuator at the pre-grasp [rad].
        closing: servo target beyond the grasp's value of each closing actuator [rad] (at least: a servo that needs more
            to reach its force limit gets more, :meth:`~synergrasp.sim.scene.PhysicsScene.saturating_error`).
        approach_time: duration of the straight-line approach [s].
        close_time: duration of the closing [s] (with ``hold_object``: to the grasp's own posture).
        squeeze_time: with ``hold_object`` (and not ``squeeze_held``), duration of the squeeze after the object is
            released [s]: the servo targets move from the grasp to ``closing`` past it.
        ramp_fraction: the servo targets move linearly from the pre-grasp to the closing targets over this
            fraction of ``close_time`` (and of ``squeeze_time``; a speed-limited closing: fingers meet the object
            slowly), then hold.
        settle_time: duration with the final targets held, after closing [s].
        check_interval: time between TorqueSwitch checks [s].
        switch_effort: fraction of the torque limit at which a proximal servo counts as saturated.
        switch_speed: proximal joint speed below which a saturated finger counts as blocked [rad/s].
        switch_checks: consecutive blocked checks before the clutch releases.
        hold_object: the object is held at its start pose (the scene's :data:`~synergrasp.sim.scene.OBJECT_HOLD`
            weld, a support like the table under a real object) during the approach and the closing, and released
            once the fingers rest at the grasp; False leaves it free throughout (the first fingers to touch it
            push it away).
        squeeze_held: with ``hold_object``, squeeze the object while it is still held and release it only for the
            settle (the protocol before the release at the grasp; the servos' load on the held object then lets go
            at once).
        lock: after the settle, hold every hand joint where it is (a non-backdrivable drive; the contacts keep
            their preload under load); None: for a hand whose sidecar says ``backdrivable = false``.
    """

    retreat: float = 0.02
    opening: float = 0.2
    closing: float = 0.3
    approach_time: float = 0.2
    close_time: float = 0.6
    squeeze_time: float = 0.4
    settle_time: float = 0.2
    ramp_fraction: float = 0.75
    check_interval: float = 0.01
    switch_effort: float = 0.9
    switch_speed: float = 0.05
    switch_checks: int = 3
    hold_object: bool = True
    squeeze_held: bool = False
    lock: bool | None = None

    def __post_init__(self) -> None:
        for name in ("retreat", "opening", "closing", "approach_time", "close_time", "squeeze_time", "settle_time",
                     "switch_speed"):
            check_positive(name, getattr(self, name), allow_zero=True)
        check_positive("check_interval", self.check_interval)
        check_positive("switch_effort", self.switch_effort)
        check_positive("ramp_fraction", self.ramp_fraction)
        check_int("switch_checks", self.switch_checks, minimum=1)


@dataclass(frozen=True)
class ValidationOptions:
    """Physics and test settings of :func:`validate_grasps`.

    Attributes:
        friction: the object's Coulomb friction coefficient.
        density: the object's density [kg/m^3] (ignored when ``mass`` is given).
        mass: the object's mass [kg], or None to take it from ``density``.
        condim: contact dimensionality (3, 4 or 6).
        noslip_iterations: iterations of MuJoCo's no-slip solver (0: off).
        gravity: magnitude of the test gravity [m/s^2].
        test_time: duration of each gravity direction [s].
        check_interval: time between pose checks [s].
        max_translation: largest allowed displacement of the object relative to the hand [m].
        max_rotation: largest allowed rotation of the object relative to the hand [rad].
        stop_at_failure: skip the remaining directions once one fails (they count as not held).
        max_start_penetration: a grasp whose hand geoms penetrate the object deeper than this [m] at the grasp
            pose itself fails without being run (MuJoCo would trap or eject the object: no physical meaning).
        test: ``"gravity"``: the 6-direction gravity test; ``"lift"``: the object stands on a table (a floor at
            its lowest point, object z up, gravity -z throughout), the hand closes on it and lifts it by
            ``lift_height`` (:meth:`~synergrasp.sim.validate.GraspTester.lift_test`; the benchmarks' table-top
            test). Hold the object (``execution.hold_object``) only where a real one would be held.
        lift_height: [m] the lift of the ``"lift"`` test.
        execution: how the grasp is executed before the test.
    """

    friction: float = DEFAULT_FRICTION
    density: float = DEFAULT_DENSITY
    mass: float | None = None
    condim: int = DEFAULT_CONDIM
    noslip_iterations: int = DEFAULT_NOSLIP_ITERATIONS
    gravity: float = 9.81
    test_time: float = 1.0
    check_interval: float = 0.05
    max_translation: float = 0.02
    max_rotation: float = float(np.deg2rad(15.0))
    stop_at_failure: bool = True
    max_start_penetration: float = 0.005
    test: str = "gravity"
    lift_height: float = 0.1
    execution: ExecutionOptions = field(default_factory=ExecutionOptions)

    def __post_init__(self) -> None:
        check_choice("test", self.test, TESTS)
        check_positive("lift_height", self.lift_height)
        for name in ("gravity", "test_time", "check_interval", "max_translation", "max_rotation",
                     "max_start_penetration"):
            check_positive(name, getattr(self, name))
        if self.test_time > MAX_TEST_TIME:
            raise InvalidParameterError(f"The 'test_time' parameter must be at most {MAX_TEST_TIME:g} s (an object "
                                        f"held that long is held). Got {self.test_time:g} instead.")
