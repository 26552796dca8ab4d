"""Closed-chain linkages (a loop of links closed by a connect or weld equality, the Robotiq 2F-85's four-bars) as a
linear coupling of the passive joints to the actuated coordinates, fitted from MuJoCo's own equilibrium.

The kinematic model is ``joints = coupling @ actuated + offset``. In a linkage the passive joints follow the actuated
ones through the loop closure (and, where the loop leaves a joint free, through its spring and limits), which is in
general not linear. So the free motion is measured, not derived: a copy of the MuJoCo model with contacts, gravity
and actuators off is stepped with the actuated joints held at each of :data:`SAMPLES` values spread over their range
(moved there from the rest pose in :data:`RAMP_STEPS` steps, then held until the passive joints come to rest), and the
passive joints at rest are fitted by least squares as an affine function of the actuated coordinates. The fit is
accepted when the loops close under it: with every sample's joints set from the fitted coupling, MuJoCo's own
equality violation (``efc_pos`` of the linkage's rows) stays within :data:`CLOSURE_TOLERANCE`. A parallelogram (the
2F-85's free motion is one to within 1.3 mrad) fits exactly; a linkage whose loops would open wider is refused with
one line giving the width. On contact the physics scene keeps the MJCF's own equalities, springs and limits: an
adaptive finger wraps there as its maker modelled it; the coupling is what the generator plans with.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from synergrasp.errors import ModelError

SAMPLES = 17
"""Samples per actuated coordinate of the linkage's free motion (for several coordinates, ``SAMPLES`` per coordinate,
seeded uniform over their box)."""
RAMP_STEPS = 200
"""Steps over which the actuated joints move from the rest pose to a sample's values."""
MAX_SETTLE_STEPS = 4000
"""Most steps a sample may take to come to rest after the ramp."""
REST_SPEED = 1e-5
"""[rad/s or m/s] the largest joint speed at rest."""
FIT_DAMPING = 0.01
"""[N m s/rad] the least joint damping of the fit's copy of the model (so undamped passive joints come to rest)."""
CLOSURE_TOLERANCE = 1e-3
"""[m] the widest a loop may open under the fitted coupling."""


def _equality_rows(data: mujoco.MjData, equalities: list[int]) -> np.ndarray:
    rows = (data.efc_type[: data.nefc] == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)) & np.isin(
        data.efc_id[: data.nefc], equalities)
    return np.flatnonzero(rows)


def _closure(model: mujoco.MjModel, data: mujoco.MjData, equalities: list[int]) -> float:
    """[m] the widest the linkage's loops open at ``data.qpos``: the largest norm over the equalities of their
    violation rows (a connect's 3 position rows; a weld's rotation rows are in radians times the torque scale)."""
    mujoco.mj_forward(model, data)
    rows = _equality_rows(data, equalities)
    return float(np.max(np.abs(data.efc_pos[rows]))) if len(rows) else 0.0


def fit_linkage(
    mj_model: mujoco.MjModel,
    name: str,
    joint_ids: list[int],
    driven: list[int],
    coupling: np.ndarray,
    offset: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    equalities: list[int],
) -> tuple[np.ndarray, np.ndarray, float]:
    """The coupling (nj, len(driven)) and offset (nj,) of a robot with a closed-chain linkage, and the widest its
    loops open under them [m].

    Args:
        mj_model: the compiled MJCF.
        name: the robot's name (for messages).
        joint_ids: the robot's MuJoCo joint ids, in the model's joint order.
        driven: indices into ``joint_ids`` of the actuated coordinates' leading joints (driven by actuators).
        coupling, offset: (nj, nc) and (nj,) the couplings the MJCF states (joint equalities, fixed tendons) over
            the ``nc`` coordinates they leave; its columns include the driven joints' and the passive joints'.
        lower, upper: (nj,) joint limits.
        equalities: ids of the connect and weld equalities that close the loops.

    Raises:
        ModelError: an actuated joint without a range, or loops that a linear coupling cannot keep closed within
            :data:`CLOSURE_TOLERANCE`.
    """
    columns = [int(np.flatnonzero(coupling[j])[0]) for j in driven]
    if np.any(~np.isfinite(lower[driven]) | ~np.isfinite(upper[driven])):
        raise ModelError(f"{name}: the actuated joints of a closed-chain linkage need a range")
    model = copy.deepcopy(mj_model)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_GRAVITY
                                  | mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    model.dof_damping[:] = np.maximum(model.dof_damping, FIT_DAMPING)
    qpos = model.jnt_qposadr[joint_ids]
    dofs = model.jnt_dofadr[joint_ids]
    na = len(driven)
    if na == 1:
        targets = np.linspace(lower[driven], upper[driven], SAMPLES)
    else:
        targets = np.random.default_rng(0).uniform(lower[driven], upper[driven], (SAMPLES * na, na))
    # the joints the MJCF couples to the driven ones are held with them; the rest of the robot's joints are passive
    held = np.flatnonzero(np.any(np.abs(coupling[:, columns]) > 0, axis=1))
    passive = np.setdiff1d(np.arange(len(joint_ids)), held)
    data = mujoco.MjData(model)
    rest = data.qpos[qpos[held]].copy()
    settled = []
    for target in targets:
        mujoco.mj_resetData(model, data)
        goal = coupling[held][:, columns] @ target + offset[held]
        for step in range(RAMP_STEPS + MAX_SETTLE_STEPS):
            share = min(1.0, (step + 1) / RAMP_STEPS)
            data.qpos[qpos[held]] = rest + share * (goal - rest)
            data.qvel[dofs[held]] = 0.0
            mujoco.mj_step(model, data)
            if share == 1.0 and np.max(np.abs(data.qvel[dofs[passive]]), initial=0.0) < REST_SPEED:
                break
        data.qpos[qpos[held]] = goal
        settled.append(data.qpos[qpos].copy())
    settled = np.array(settled)
    design = np.column_stack([targets, np.ones(len(targets))])
    solution, *_ = np.linalg.lstsq(design, settled, rcond=None)
    fitted_coupling, fitted_offset = solution[:na].T, solution[na]
    fitted_coupling[held] = coupling[held][:, columns]  # what the MJCF states stays exact
    fitted_offset[held] = offset[held]
    widest = 0.0
    for target in targets:
        data.qpos[qpos] = fitted_coupling @ target + fitted_offset
        widest = max(widest, _closure(model, data, equalities))
    if widest > CLOSURE_TOLERANCE:
        names = ", ".join(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_EQUALITY, e) or f"equality{e}"
                          for e in equalities)
        raise ModelError(f"{name}: the closed-chain linkage ({names}) does not follow its actuated joints linearly: "
                         f"its loops open by up to {widest * 1e3:.1f} mm under the best linear coupling "
                         f"(at most {CLOSURE_TOLERANCE * 1e3:g} mm); not supported")
    return fitted_coupling, fitted_offset, widest
