"""The synergy-space hand controller: convergence in the synergy subspace, per-motor stops, re-projection, speed
limit, and the SVH in MuJoCo closing on an obstacle that blocks one finger."""

import synergrasp  # noqa: F401, I001  (first: it picks the headless MUJOCO_GL before mujoco loads)
import mujoco
import numpy as np
import pytest

from synergrasp.control import HandControlSettings, HandState, SynergyHandController
from synergrasp.ensemble import HandCoupling
from synergrasp.errors import InvalidParameterError
from synergrasp.objects import parse_spec
from synergrasp.robots import load_robot
from synergrasp.sim.scene import physics_scene

NU = 9
LOWER, UPPER = np.zeros(NU), np.full(NU, 1.5)


def _basis(seed=0, ns=3):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(NU, ns)))
    return np.full(NU, 0.6), q.T  # mean (nu,), orthonormal rows (ns, nu)


def _run(controller, steps, dt=0.002, efforts=None):
    state = controller.start()
    for k in range(steps):
        state = controller.step(state, np.zeros(NU) if efforts is None else efforts(k, state), dt)
    return state


def test_converges_to_the_synergy_target_and_stays_in_the_subspace():
    mean, S = _basis()
    target = np.array([0.2, -0.1, 0.15])
    open_motors = mean + np.array([-0.3, 0.1, 0.2]) @ S  # an open hand inside the synergy subspace
    controller = SynergyHandController(mean, S, LOWER, UPPER, np.full(NU, np.inf), target, open_motors,
                                       HandControlSettings(overshoot=0.0, max_speed=10.0))
    np.testing.assert_allclose(controller.closing_motors, mean + target @ S)
    state = controller.start()
    projector = np.eye(NU) - S.T @ S
    for _ in range(3000):
        state = controller.step(state, np.zeros(NU), 0.002)
        np.testing.assert_allclose(projector @ (state.motors - mean), 0.0, atol=1e-12)
    np.testing.assert_allclose(S @ (state.motors - mean), target, atol=1e-6)
    assert controller.done(state)


def test_overshoot_lies_beyond_the_target_on_the_line_from_the_open_hand():
    mean, S = _basis(1)
    target, open_sigma = np.array([0.3, 0.0, -0.1]), np.array([-0.2, 0.1, 0.0])
    controller = SynergyHandController(mean, S, np.full(NU, -5.0), np.full(NU, 5.0), np.ones(NU), target,
                                       mean + open_sigma @ S, HandControlSettings(overshoot=0.5))
    np.testing.assert_allclose(controller.closing_sigma, target + 0.5 * (target - open_sigma))


def test_a_motor_stops_after_its_threshold_and_the_others_go_on():
    mean, S = _basis(2)
    thresholds = np.full(NU, 0.3)
    controller = SynergyHandController(mean, S, LOWER, UPPER, thresholds, np.array([0.3, 0.2, -0.2]), mean,
                                       HandControlSettings(stop_checks=3, reprojection=False))
    blocked = 4

    def efforts(k, state):
        tau = np.zeros(NU)
        if k >= 100:
            tau[blocked] = 0.31
        return tau

    state = controller.start()
    for k in range(102):
        state = controller.step(state, efforts(k, state), 0.002)
    assert not state.stopped.any()  # two steps above the threshold are not enough
    state = controller.step(state, efforts(102, state), 0.002)
    assert state.stopped[blocked] and state.stopped.sum() == 1
    held = state.motors[blocked]
    for k in range(103, 2000):
        state = controller.step(state, efforts(k, state), 0.002)
    assert state.motors[blocked] == held
    free = np.arange(NU) != blocked
    np.testing.assert_allclose(state.motors[free], controller.closing_motors[free], atol=1e-3)


@pytest.mark.parametrize("margin", [0.0, 0.1, 2.0])
def test_a_stopped_motor_grips_a_fixed_margin_past_its_stop_position(margin):
    mean, S = _basis(3)
    target = np.array([0.3, 0.2, -0.2])
    controller = SynergyHandController(mean, S, LOWER, UPPER, np.full(NU, 0.3), target, mean,
                                       HandControlSettings(grip_margin=margin))
    blocked = int(np.argmax(np.abs(controller.closing_direction)))
    direction = controller.closing_direction[blocked]
    assert direction != 0
    state = controller.start()
    for k in range(200):
        tau = np.zeros(NU)
        tau[blocked] = 0.5 if k >= 50 else 0.0
        before = state.motors[blocked]
        state = controller.step(state, tau, 0.002)
        if k == 50 + controller.settings.stop_checks - 1:  # the step it stops
            assert state.stopped[blocked]
            expected = np.clip(before + margin * direction, LOWER[blocked], UPPER[blocked])
            assert state.motors[blocked] == pytest.approx(expected)
            gripped = state.motors[blocked]
    assert state.motors[blocked] == gripped  # the grip reference stays


def test_reprojection_keeps_the_synergy_velocity_of_the_whole_hand():
    mean, S = _basis(3)
    controller = SynergyHandController(mean, S, np.full(NU, -5.0), np.full(NU, 5.0), np.ones(NU),
                                       np.array([0.5, -0.3, 0.2]), mean,
                                       HandControlSettings(reprojection_damping=0.0, max_speed=100.0))
    state = controller.start()
    stopped = np.zeros(NU, dtype=bool)
    stopped[[1, 5]] = True
    state = HandState(state.motors, stopped, state.over)
    velocity = controller.velocity(state)
    desired = controller.settings.gain * (controller.closing_motors - state.motors)
    np.testing.assert_allclose(velocity[stopped], 0.0)
    np.testing.assert_allclose(S @ velocity, S @ desired, atol=1e-12)  # the synergy motion is kept
    plain = SynergyHandController(mean, S, np.full(NU, -5.0), np.full(NU, 5.0), np.ones(NU), np.array([0.5, -0.3, 0.2]),
                                  mean, HandControlSettings(reprojection=False, max_speed=100.0))
    assert np.linalg.norm(S @ plain.velocity(state) - S @ desired) > 1e-3  # without it, it is not


def test_speed_limit_and_validation():
    mean, S = _basis(4)
    controller = SynergyHandController(mean, S, LOWER, UPPER, np.ones(NU), np.array([1.0, 0.0, 0.0]), LOWER,
                                       HandControlSettings(max_speed=0.25))
    assert np.abs(controller.velocity(controller.start())).max() == pytest.approx(0.25)
    with pytest.raises(InvalidParameterError, match="'thresholds'"):
        SynergyHandController(mean, S, LOWER, UPPER, np.zeros(NU), np.zeros(3), LOWER)
    with pytest.raises(InvalidParameterError, match="'target'"):
        SynergyHandController(mean, S, LOWER, UPPER, np.ones(NU), np.zeros(2), LOWER)
    with pytest.raises(InvalidParameterError, match="'gain'"):
        HandControlSettings(gain=-1.0)


def test_svh_in_mujoco_blocked_finger_stops_while_the_others_close():
    hand = load_robot("schunk_svh")
    coupling = HandCoupling.from_robot(hand)
    # a small cube in the index finger's closing path (hand base frame), clear of the middle finger
    cube_in_base = np.array([-0.027, 0.045, 0.178])
    scene = physics_scene(hand, parse_spec("box:length=0.012,width=0.012,height=0.012"), fixed_object=True)
    model, data = scene.model, mujoco.MjData(scene.model)
    scene.set_base(data, -cube_in_base, np.eye(3))
    mujoco.mj_forward(model, data)
    servos = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in coupling.motor_names])
    flexion = np.isin(coupling.motor_names, ("index_distal", "index_proximal", "middle_distal", "middle_proximal",
                                             "ring", "pinky"))
    direction = flexion / np.sqrt(flexion.sum())  # one synergy: close the four fingers together
    target_motor = 0.7
    limits = np.max(np.abs(model.actuator_forcerange[servos]), axis=1)
    controller = SynergyHandController(np.zeros(NU), direction[None], coupling.motor_lower, coupling.motor_upper,
                                       0.3 * limits, [target_motor * np.sqrt(flexion.sum())], coupling.motor_lower,
                                       HandControlSettings(overshoot=0.0, grip_margin=0.0))
    state = controller.start()
    dt = model.opt.timestep
    touched = set()
    for _ in range(int(2.5 / dt)):
        state = controller.step(state, data.actuator_force[servos], dt)
        data.ctrl[servos] = state.motors
        mujoco.mj_step(model, data)
        touched |= {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) or ""
                    for g in np.concatenate([data.contact.geom1[:data.ncon], data.contact.geom2[:data.ncon]])}
    names = np.array(coupling.motor_names)
    index = np.isin(names, ("index_distal", "index_proximal"))
    assert state.stopped[index].any()  # the blocked finger stopped ...
    assert not state.stopped[flexion & ~index].any()  # ... the others did not
    # the others close to the target and, re-projected, a little beyond (they take over the index's share)
    assert np.all(state.motors[flexion & ~index] >= target_motor - 1e-3)
    assert state.motors[index & state.stopped].max() < target_motor - 0.1
    assert any(name.startswith("index") for name in touched)  # and the cube was what stopped it
    assert not any(name.startswith(("middle", "ring", "little")) for name in touched)


def test_held_posture_motors_keep_their_value_and_the_rest_carry_their_synergy_motion():
    """Motors held from the start (the SVH's thumb opposition and spread) never move; with re-projection the free
    motors' synergy velocity is the least-squares best for the desired one (damping 0: exact where S_F is full rank)."""
    mean, S = _basis(3)
    held = np.zeros(NU, dtype=bool)
    held[[1, 8]] = True
    open_motors = mean + np.array([-0.2, 0.1, 0.0]) @ S
    controller = SynergyHandController(mean, S, np.full(NU, -5.0), np.full(NU, 5.0), np.full(NU, np.inf),
                                       np.array([0.3, -0.1, 0.2]), open_motors,
                                       HandControlSettings(reprojection_damping=0.0, max_speed=100.0))
    state = controller.start(held=held)
    assert np.array_equal(state.stopped, held)
    desired = controller.settings.gain * (controller.closing_motors - state.motors)
    velocity = controller.velocity(state)
    np.testing.assert_array_equal(velocity[held], 0.0)
    np.testing.assert_allclose(S @ velocity, S @ desired, atol=1e-10)  # 7 free motors can give any 3-D synergy rate
    for _ in range(200):
        state = controller.step(state, np.zeros(NU), 0.002)
    np.testing.assert_array_equal(state.motors[held], open_motors[held])
