"""The two kinematics engines on the batch sizes of the CLIK solvers: MuJoCo row by row against the folded NumPy pass.

Usage: python benchmarks/bench_kinematics_engines.py [--robots kuka_lwr4 schunk_svh barrett] [--repeat 5]

For each robot and batch size, the best of --repeat calls of ``site_poses_and_jacobians`` (poses and Jacobians of
the fingertip sites, or of the flange of an arm) with each engine forced, the baseline being the folded pass (the
only engine before); the last column is the engine ``MUJOCO_BATCH`` picks. Both engines' results are compared.
"""

from __future__ import annotations

import argparse
import os
import platform

import mujoco
import numpy as np
from bench_kinematics import _best_of  # this folder is on the path of a script run from it

from synergrasp.robots import kinematics, load_robot

BATCHES = (1, 8, 32, 64, 128, 256, 1024)


def _run(model, q, sites, threshold: int):
    kinematics.MUJOCO_BATCH = threshold
    return kinematics.site_poses_and_jacobians(model, q, sites)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["kuka_lwr4", "schunk_svh", "barrett"])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    chosen = kinematics.MUJOCO_BATCH
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, NumPy {np.__version__}, MuJoCo {mujoco.__version__}; "
          f"best of {args.repeat}; MUJOCO_BATCH = {chosen}")
    print(f"{'robot':<12}{'batch':>7}{'folded [ms]':>13}{'MuJoCo [ms]':>13}{'speed-up':>10}{'max diff':>10}  picked")
    rng = np.random.default_rng(0)
    try:
        for name in args.robots:
            model = load_robot(name)
            sites = list(model.fingertip_sites) if model.kind == "hand" else [model.flange_site]
            low = np.where(np.isfinite(model.joint_lower), model.joint_lower, -np.pi)
            high = np.where(np.isfinite(model.joint_upper), model.joint_upper, np.pi)
            for batch in BATCHES:
                q = rng.uniform(low, high, size=(batch, model.nj))
                folded = _best_of(args.repeat, lambda: _run(model, q, sites, 0))
                by_mujoco = _best_of(args.repeat, lambda: _run(model, q, sites, 10**9))
                a, b = _run(model, q, sites, 0), _run(model, q, sites, 10**9)
                diff = max(np.abs(a[0].position - b[0].position).max(), np.abs(a[1] - b[1]).max())
                picked = "MuJoCo" if batch <= chosen else "folded"
                print(f"{name:<12}{batch:>7}{1e3 * folded:>13.3f}{1e3 * by_mujoco:>13.3f}"
                      f"{folded / by_mujoco:>9.1f}x{diff:>10.1e}  {picked}")
    finally:
        kinematics.MUJOCO_BATCH = chosen


if __name__ == "__main__":
    main()
