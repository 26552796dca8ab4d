"""Benchmark: the default generation run (Barrett, spray flask, 5 x 637 trials) against a naive per-trial SLSQP solve.

Prints wall time, feasible fraction and feasible grasps per second of the batched engine (approach, close, restarts,
polish), and of the baseline (SciPy SLSQP on the same weighted residuals and the exact signed distance, one trial at a
time from the approached open hand, analytic gradient) on a subset, in the same run.
Usage: python benchmarks/bench_generate.py [--positions 5 --orientations 637 --subset 20 --workers N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import minimize

from synergrasp.generate import GraspProblem, Trials, approach, generate_grasps, make_trials
from synergrasp.generate.problem import initial_witness, linearize, linearize_distances
from synergrasp.grasp.contacts import evaluate_grasps
from synergrasp.objects import get_object
from synergrasp.robots import load_robot
from synergrasp.spatial import matrix_exp


def slsqp_baseline(hand, obj, trials, iterations: int) -> tuple[np.ndarray, float]:
    """Feasible flags and wall time of SLSQP run trial by trial on ``min ||r||^2`` over (dh, dw, da) steps."""
    problem = GraspProblem(hand, obj)
    lower, upper = problem.bounds
    feasible = np.zeros(len(trials), dtype=bool)
    start = time.perf_counter()
    for i in range(len(trials)):
        h0, R0, a0 = trials.position[i : i + 1], trials.rotation[i : i + 1], trials.actuated[i : i + 1]
        witness = [initial_witness(problem, h0, R0, a0)]
        contacting = problem.contact_set(linearize_distances(problem, h0, R0, a0, witness[0]))

        def state(x):
            return h0 + x[None, :3], R0 @ _exp(x[3:6]), x[None, 6:]

        def fun(x):
            h, R, a = state(x)
            lin = linearize(problem, h, R, a, witness[0], contacting)
            witness[0] = lin.witness
            return float(lin.cost[0]), lin.jacobian[0].T @ lin.residual[0]

        bounds = [(None, None)] * 6 + list(zip(lower, upper))
        x0 = np.r_[np.zeros(6), a0[0]]
        result = minimize(fun, x0, jac=True, method="SLSQP", bounds=bounds, options={"maxiter": iterations})
        h, R, a = state(result.x)
        feasible[i] = evaluate_grasps(hand, obj, h, R, hand.joints_from_actuated(a)).feasible[0]
    return feasible, time.perf_counter() - start


def _exp(w):
    return matrix_exp(w[None])[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hand", default="barrett")
    parser.add_argument("--object", default="spray_flask")
    parser.add_argument("--positions", type=int, default=5)
    parser.add_argument("--orientations", type=int, default=637)
    parser.add_argument("--subset", type=int, default=20)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    hand, obj = load_robot(args.hand), get_object(args.object)
    start = time.perf_counter()
    grasps = generate_grasps(hand, obj, positions=args.positions, orientations=args.orientations, workers=args.workers)
    wall = time.perf_counter() - start
    count = int(grasps.feasible.sum())
    print(f"batched engine: {len(grasps)} trials in {wall:.1f} s, feasible {count} ({count / len(grasps):.1%}), "
          f"{count / wall:.2f} feasible grasps/s")
    trials = make_trials(hand, obj, args.positions, args.orientations, 0)
    subset = trials.subset(np.linspace(0, len(trials) - 1, args.subset).round().astype(int))
    # the baseline starts where the batched engine's closing starts: the open hand moved in until it touches
    touching, _ = approach(GraspProblem(hand, obj), subset)
    subset = Trials(touching, subset.rotation, subset.actuated, subset.aim)
    feasible, seconds = slsqp_baseline(hand, obj, subset, iterations=200)
    print(f"SLSQP baseline: {len(subset)} trials in {seconds:.1f} s ({seconds / len(subset) * 1e3:.0f} ms/trial), "
          f"feasible {feasible.mean():.1%}, {feasible.sum() / seconds:.2f} feasible grasps/s")
    ratio = f"{(count / wall) / (feasible.sum() / seconds):.1f}x" if feasible.any() else "n/a (the baseline found none)"
    print(f"per-trial speed-up: {(seconds / len(subset)) / (wall / len(grasps)):.1f}x, feasible grasps/s ratio: {ratio}")


if __name__ == "__main__":
    main()
