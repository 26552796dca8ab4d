"""Point Jacobians (the generator's linearization, ``robots.kinematics.point_jacobians``) against the per-body loop
they replaced, in the same run: the four points per body of ``generate.problem._frames`` at the open hand.

    python benchmarks/bench_point_jacobians.py [--hand H ...] [--batch 3 100] [--repeats 20]

Prints one markdown row per hand and batch: the best time of the loop, of ours, the ratio, and whether the two
give the same numbers to the bit.
"""

from __future__ import annotations

import argparse

import numpy as np
from bench_synthesis import best_time  # this folder is on the path of a script run from it

from synergrasp.robots import load_robot
from synergrasp.robots.hand_closing import open_hand
from synergrasp.robots.kinematics import _body_points, _forward, _needed_bodies, _translational_block, point_jacobians


def per_body_loop(model, q: np.ndarray, bodies: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The code before: every body's points and Jacobian block one body at a time."""
    state = _forward(model, q, _needed_bodies(model, bodies), track_joints=True)
    batch = q.shape[0]
    position = np.empty((batch, len(bodies), 3))
    J = np.zeros((batch, len(bodies), 3, model.nj))
    for b in np.unique(bodies):
        rows = np.flatnonzero(bodies == b)
        p = _body_points(state, int(b), points[rows], batch)
        position[:, rows] = p
        J[:, rows] = _translational_block(model, state, int(b), p, batch)
    return position, J @ model.coupling


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--hand", action="append", help="hand name or MJCF path (repeat; default barrett)")
    parser.add_argument("--batch", type=int, nargs="+", default=[3, 100])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    print("| hand | batch | per-body loop [ms] | ours [ms] | loop / ours | same to the bit |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name in args.hand or ["barrett"]:
        model = load_robot(name)
        nbody = len(model.tree.body_names)
        bodies = np.repeat(np.arange(nbody), 4)
        points = np.tile(np.vstack([np.zeros(3), np.eye(3)]), (nbody, 1))
        for batch in args.batch:
            q = model.joints_from_actuated(np.broadcast_to(open_hand(model), (batch, model.na)).copy())
            ours = point_jacobians(model, q, bodies, points, actuated=True)
            loop = per_body_loop(model, q, bodies, points)
            same = all(np.array_equal(a, b) for a, b in zip(ours, loop))
            t_loop = best_time(lambda: per_body_loop(model, q, bodies, points), args.repeats)
            t_ours = best_time(lambda: point_jacobians(model, q, bodies, points, actuated=True), args.repeats)
            label = name.split("/")[-2] if "/" in name else name
            print(f"| {label} | {batch} | {1e3 * t_loop:.2f} | {1e3 * t_ours:.2f} | {t_loop / t_ours:.1f}x | {same} |",
                  flush=True)


if __name__ == "__main__":
    main()
