"""The exact closest-point query of a mesh (``objects.mesh_distance.MeshDistanceField``: libigl's AABB tree) against
trimesh's own ``trimesh.proximity.closest_point`` (an R-tree of triangle boxes, then NumPy) on the same points, in the
same run: CPU microseconds per point, the largest difference of the two distances, and ours against the brute force
(the closest point on every triangle) on the first 200 points.

    python benchmarks/bench_mesh_query.py ../shared/ecosystem/objects/ycb/006_mustard_bottle/006_mustard_bottle.obj \\
        ../shared/ecosystem/hands/shadow_hand/assets/f_distal_pst.obj?scale=0.001
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh

from synergrasp.objects.mesh_distance import MeshDistanceField, closest_points_on_triangles

BRUTE_FORCE_POINTS = 200


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("meshes", nargs="+", help="mesh files, optionally PATH?scale=S")
    parser.add_argument("--points", type=int, default=20000, help="query points per mesh (default %(default)s)")
    args = parser.parse_args()
    print("| mesh | faces | points | ours: CPU us per point | trimesh: CPU us per point | trimesh / ours "
          "| max difference to trimesh [m] | max difference to brute force [m] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for spec in args.meshes:
        path, _, scale = spec.partition("?scale=")
        mesh = trimesh.load(path, force="mesh")
        mesh.apply_scale(float(scale or 1.0))
        rng = np.random.default_rng(0)
        extent = float(np.linalg.norm(mesh.extents))
        near = mesh.sample(args.points * 4 // 5, seed=0) + rng.normal(0.0, 0.02 * extent, (args.points * 4 // 5, 3))
        far = mesh.bounds.mean(axis=0) + rng.uniform(-extent, extent, (args.points - len(near), 3))
        points = np.concatenate([near, far])
        field = MeshDistanceField(np.asarray(mesh.vertices), np.asarray(mesh.faces))
        start = time.process_time()
        distance = np.abs(field.query(points)[0])
        ours = time.process_time() - start
        start = time.process_time()
        _, reference, _ = trimesh.proximity.closest_point(mesh, points)
        theirs = time.process_time() - start
        triangles = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
        brute = np.array([np.min(np.linalg.norm(p - closest_points_on_triangles(
            np.repeat(p[None], len(triangles), 0), triangles)[0], axis=1)) for p in points[:BRUTE_FORCE_POINTS]])
        print(f"| {path.rsplit('/', 1)[-1]} | {len(mesh.faces)} | {len(points)} | {ours / len(points) * 1e6:.1f} "
              f"| {theirs / len(points) * 1e6:.1f} | {theirs / ours:.0f}x | {np.max(np.abs(distance - reference)):.1e} "
              f"| {np.max(np.abs(distance[:BRUTE_FORCE_POINTS] - brute)):.1e} |")


if __name__ == "__main__":
    main()
