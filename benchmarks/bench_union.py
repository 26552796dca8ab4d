"""The spray flask's signed distance (a union of 6 primitives) against every part evaluated everywhere, in one run.

Usage: python benchmarks/bench_union.py [--points 400000] [--repeats 3]

Query points: surface samples of the flask moved by 1 cm Gaussian noise (where the exact checks and the grid build
ask). The baseline is the union's definition: each part's distance at every point, the minimum, and the gradient of
the first nearest part. Both must agree to the bit.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from synergrasp.objects import get_object


def _baseline(parts, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    distances = np.stack([part.signed_distance(points) for part in parts])
    results = [part.signed_distance_and_gradient(points) for part in parts]
    nearest = np.argmin(np.stack([r[0] for r in results]), axis=0)
    gradients = np.stack([r[1] for r in results])[nearest, np.arange(len(points))]
    return distances.min(axis=0), np.stack([r[0] for r in results]).min(axis=0), gradients


def _best(function, repeats: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=400_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    flask = get_object("spray_flask")
    rng = np.random.default_rng(0)
    surface = flask.sample_surface(args.points // 20, seed=0).points
    points = (surface[:, None, :] + rng.normal(0.0, 0.01, size=(len(surface), 20, 3))).reshape(-1, 3)
    union_sd, sd = _best(lambda: flask.signed_distance(points), args.repeats)
    union_grad, (sd2, gradient) = _best(lambda: flask.signed_distance_and_gradient(points), args.repeats)
    base_time, (base_sd, base_sd2, base_gradient) = _best(lambda: _baseline(flask.parts, points), args.repeats)
    parts_sd = _best(lambda: np.stack([p.signed_distance(points) for p in flask.parts]).min(axis=0), args.repeats)[0]
    same = np.array_equal(sd, base_sd) and np.array_equal(sd2, base_sd2) and np.array_equal(gradient, base_gradient)
    print(f"{len(points)} points near the flask ({len(flask.parts)} parts), best of {args.repeats}:")
    print(f"  distance:            union {union_sd:.3f} s, every part everywhere {parts_sd:.3f} s "
          f"({parts_sd / union_sd:.2f}x)")
    print(f"  distance + gradient: union {union_grad:.3f} s, every part everywhere {base_time - parts_sd:.3f} s "
          f"({(base_time - parts_sd) / union_grad:.2f}x)")
    print(f"  identical to the bit: {same}")


if __name__ == "__main__":
    main()
