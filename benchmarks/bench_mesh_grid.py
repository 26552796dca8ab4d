"""The generator's cached signed distance of a mesh (issue 15: scans as they come): the narrow band (exact values
within ``MESH_BAND`` of the surface, lower bounds with their sign beyond, from every second node) against every node
exact, in the same run; the time to build and how the two grids differ.

    python benchmarks/bench_mesh_grid.py /work/shared/ecosystem/objects/ycb/006_mustard_bottle/006_mustard_bottle.obj
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from synergrasp.generate.sdf_grid import MESH_BAND, GridSignedDistance
from synergrasp.objects import get_object


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("mesh", help="mesh path or object spec")
    args = parser.parse_args()
    obj = get_object(args.mesh)
    obj.signed_distance(np.zeros((1, 3)))  # build the exact query structure outside the timings
    start = time.process_time()
    banded = GridSignedDistance.build(obj)
    banded_seconds = time.process_time() - start
    start = time.process_time()
    exact = GridSignedDistance.build(obj, band=1e3)
    exact_seconds = time.process_time() - start
    near = np.abs(exact.values) < MESH_BAND
    print(f"| nodes | nodes equal to the exact | CPU s, every node exact | CPU s, narrow band | speed-up "
          f"| max difference within {MESH_BAND * 1000:g} mm | signs equal | never above the exact |\n"
          f"| --- | --- | --- | --- | --- | --- | --- | --- |\n"
          f"| {exact.values.size} | {np.mean(banded.values == exact.values):.1%} | {exact_seconds:.1f} "
          f"| {banded_seconds:.1f} | {exact_seconds / banded_seconds:.1f}x "
          f"| {np.abs(banded.values - exact.values)[near].max():.1e} m "
          f"| {np.mean(np.sign(banded.values) == np.sign(exact.values)):.1%} "
          f"| {bool(np.all(np.abs(banded.values) <= np.abs(exact.values) + 1e-12))} |")


if __name__ == "__main__":
    main()
