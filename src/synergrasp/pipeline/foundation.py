"""The demo's robot section: every built-in robot compiled from its MJCF file, its batched kinematics checked
against MuJoCo's own on random configurations and timed against a loop over ``mj_kinematics``, and renders of the
hands and of the arm with its hand."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from synergrasp.pipeline.ledger import Ledger, step_key
from synergrasp.progress import Console
from synergrasp.report.html import Section
from synergrasp.robots import builtin_robot_names, load_robot, site_poses
from synergrasp.sim.render import render_grasp, save_png


def draw_once(path: Path, draw: Callable[[], object], log: Console, ledger: Ledger, key: str) -> Path:
    """Write the figure ``draw()`` returns (a matplotlib figure, or an RGB image array) to ``path`` unless the
    ledger has that file made with ``key`` (the key of the data it shows); return ``path``."""
    if not ledger.fresh(path, key):
        log(f"  figure {path.name}")
        result = draw()
        if isinstance(result, np.ndarray):
            save_png(result, path)
        else:
            from synergrasp.report.figures import save_figure

            save_figure(result, path)
        ledger.record(path, key)
    return path


def _kinematics_check(name: str, samples: int = 5000, seed: int = 0) -> dict:
    """Largest difference [m] between batched site positions and MuJoCo's, and both rates [site poses/s]."""
    robot = load_robot(name)
    m = robot.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.joint_lower, robot.joint_upper, size=(samples, robot.nj))
    qadr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in robot.joint_names]
    site_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in robot.tree.site_names]
    start = time.perf_counter()
    reference = np.empty((samples, len(site_ids), 3))
    for i in range(samples):
        d.qpos[qadr] = q[i]
        mujoco.mj_kinematics(m, d)
        reference[i] = d.site_xpos[site_ids]
    loop_time = time.perf_counter() - start
    start = time.perf_counter()
    ours = site_poses(robot, q).position
    batched_time = time.perf_counter() - start
    return {
        "robot": name,
        "kind": robot.kind,
        "joints": robot.nj,
        "actuated": robot.na,
        "sites": len(site_ids),
        "max_site_error_m": float(np.abs(ours - reference).max()),
        "loop_site_poses_per_s": samples * len(site_ids) / loop_time,
        "batched_site_poses_per_s": samples * len(site_ids) / batched_time,
    }


def _closed_pose(name: str, fraction: float) -> np.ndarray:
    robot = load_robot(name)
    actuated = robot.actuated_lower + fraction * (robot.actuated_upper - robot.actuated_lower)
    return robot.joints_from_actuated(actuated)


def robots_section(figures: Path, log: Console, ledger: Ledger) -> tuple[list[dict], Section]:
    """Check and render every built-in robot; return the checks and the report section."""
    log("robots: compile every built-in MJCF, check batched kinematics against MuJoCo, render")
    checks = [_kinematics_check(name) for name in builtin_robot_names()]
    renders: list[tuple[Path, str, int]] = []
    key = step_key("robots", {})
    for name, fraction in (("barrett", 0.0), ("barrett", 0.5), ("schunk_svh", 0.0), ("schunk_svh", 0.5),
                           ("human_hand", 0.4), ("kuka_lwr4_svh", 0.55)):
        path = draw_once(figures / f"robot_{name}_{int(fraction * 100)}.png",
                         lambda: render_grasp(load_robot(name), None, _closed_pose(name, fraction), width=480,
                                              height=360), log, ledger, key)
        renders.append((path, f"{name}, actuated joints at {fraction:.0%} of their range", 300))
    table = [
        [c["robot"], c["kind"], c["joints"], c["actuated"], c["sites"], f"{c['max_site_error_m']:.1e}",
         f"{c['batched_site_poses_per_s'] / c['loop_site_poses_per_s']:.1f}x"]
        for c in checks
    ]
    section = Section(
        "Robots",
        ["Each built-in robot is compiled by MuJoCo from the MJCF file shipped in the package. Batched kinematics is "
         "compared with MuJoCo's mj_kinematics at 5,000 random configurations (largest site position difference) and "
         "timed against that loop in the same run (docs/benchmarks.md has the 100,000-configuration benchmark)."],
        tables=[(["robot", "kind", "joints", "actuated", "sites", "max error [m]", "batched vs loop"], table)],
        figures=renders,
    )
    return checks, section
