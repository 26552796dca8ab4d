"""What the checks on reading a file cost (issue 18): a grasp file of N rows read with its checksum verified,
against the same read with the checksum check skipped (the baseline, in the same run), and the read of the same
file after an edit with h5py (checksum no longer matching: the child process reads it first).

    python benchmarks/bench_file_checks.py --rows 100000
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import h5py
import numpy as np
from scipy.spatial.transform import Rotation

from bench_synthesis import best_time  # this folder is on the path of a script run from it
from synergrasp.grasp.record import GraspSet
from synergrasp.io import _hdf5, read_grasps, write_grasps


def grasp_set(rows: int) -> GraspSet:
    rng = np.random.default_rng(0)
    joints = tuple(f"j{k}" for k in range(8))
    return GraspSet(hand="barrett", object="sphere:diameter=0.07", joint_names=joints,
                    position=rng.normal(size=(rows, 3)), rotation=Rotation.random(rows, random_state=0).as_matrix(),
                    joints=rng.uniform(0, 1, (rows, 8)), feasible=rng.random(rows) < 0.5, epsilon=rng.random(rows),
                    volume=rng.random(rows), penetration=rng.random(rows) * 1e-3,
                    contacts=rng.integers(0, 6, rows))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=100_000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "grasps.h5"
        write_grasps(path, grasp_set(args.rows))
        size = path.stat().st_size / 1e6
        verified = best_time(lambda: read_grasps(path), 5)
        checksum = best_time(lambda: _hdf5._checksum_matches(path), 5)
        original = _hdf5._checksum_matches
        _hdf5._checksum_matches = lambda _: True
        try:
            unchecked = best_time(lambda: read_grasps(path), 5)
        finally:
            _hdf5._checksum_matches = original
        with h5py.File(path, "r+") as handle:
            handle.attrs["note"] = "edited"
        edited = best_time(lambda: read_grasps(path), 3)
    print(f"grasp file of {args.rows} rows, {size:.1f} MB")
    print(f"  read, checksum skipped (baseline): {1e3 * unchecked:8.1f} ms")
    print(f"  read, checksum verified:           {1e3 * verified:8.1f} ms  ({verified / unchecked:.2f}x; the "
          f"checksum alone {1e3 * checksum:.1f} ms)")
    print(f"  read after an h5py edit (child):   {1e3 * edited:8.1f} ms  ({edited / unchecked:.2f}x)")


if __name__ == "__main__":
    main()
