"""Mesh collision geoms (issue 13, item 3): sampling at the requested spacing against the old every-vertex sampling,
on a hand with mesh collision geoms, in one run.

The hand: a palm box on the Shadow Hand's forearm collision mesh (452 faces, 0.11 m^2), two fingers and a thumb, each
a capsule proximal link and the Shadow Hand's distal phalanx mesh (f_distal_pst: 5374 faces, th_distal_pst: 4752),
read by absolute path from ../shared/ecosystem (absent: the benchmark says so and stops). The Shadow Hand itself is not
loadable here (its J1 + J2 tendon actuators are refused), hence this hand.

Baseline (re-implemented here, nowhere else): every mesh vertex and face centre as the samples of a mesh geom at any
spacing, and no projection onto the mesh in the ascent (the code before this change). Measured: the sample counts,
``generate_grasps`` (workers=1) of a few trials on a 6 cm sphere, then ``evaluate_grasps`` of the grasps it made.
Usage: python benchmarks/bench_mesh_hand.py [--positions 1 --orientations 8]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from synergrasp.generate import generate_grasps
from synergrasp.grasp import contacts
from synergrasp.grasp.contacts import evaluate_grasps, hand_collision_geoms, hand_surface_points
from synergrasp.grasp.mesh_geom import MeshGeometry
from synergrasp.objects.primitives import Sphere
from synergrasp.robots.model import RobotModel, compile_model

ASSETS = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands" / "shadow_hand" / "assets"


def _finger(name: str, x: float, y: float, mesh: str, flip: bool) -> str:
    turn = ' euler="0 0 3.14159265358979"' if flip else ""
    return f"""
      <body name="{name}" pos="{x} {y} 0.0"{turn}>
        <joint name="{name}_j1" axis="1 0 0" range="-0.3 1.2"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.009"/>
        <body name="{name}_distal" pos="0 0 0.045">
          <joint name="{name}_j2" axis="1 0 0" range="0 1.4"/>
          <geom type="mesh" mesh="{mesh}"/>
          <site name="{name}_tip" pos="0 -0.008 0.015"/>
        </body>
      </body>"""


def mesh_hand() -> RobotModel:
    """The benchmark hand (compiled afresh on every call, so that each has its own caches)."""
    scale = 'scale="0.001 0.001 0.001"'
    xml = f"""
<mujoco model="mesh_bench_hand">
  <compiler angle="radian"/>
  <asset>
    <mesh name="forearm" file="{ASSETS / 'forearm_collision.obj'}" {scale}/>
    <mesh name="f_distal" file="{ASSETS / 'f_distal_pst.obj'}" {scale}/>
    <mesh name="th_distal" file="{ASSETS / 'th_distal_pst.obj'}" {scale}/>
  </asset>
  <worldbody>
    <body name="base">
      <geom type="mesh" mesh="forearm" pos="0 0 -0.12"/>
      <geom type="box" pos="0 0 -0.01" size="0.04 0.03 0.01"/>
      <site name="palm" pos="0 0 0"/>
      {_finger("ff", -0.02, 0.02, "f_distal", False)}
      {_finger("mf", 0.02, 0.02, "f_distal", False)}
      {_finger("th", 0.0, -0.025, "th_distal", True)}
    </body>
  </worldbody>
</mujoco>"""
    sites = ["ff_tip", "mf_tip", "th_tip"]
    return compile_model(mujoco.MjModel.from_xml_string(xml), name="mesh_bench_hand",
                         sidecar={"palm_site": "palm", "approach_axis": [0, 0, 1], "fingertip_sites": sites,
                                  "contact_sites": sites})


def _old_samples(self: MeshGeometry, covering: float) -> np.ndarray:
    """The baseline: every vertex and every face centre, at any spacing."""
    return np.concatenate([self.vertices, self.vertices[self.faces].mean(axis=1)])


def _old_project(self: MeshGeometry, points: np.ndarray) -> np.ndarray:
    return points


def _run(hand: RobotModel, obj: Sphere, trials: tuple[int, int], poses: tuple | None = None) -> dict:
    """Times [s] of generation (cold: the samples are made in it), then of evaluate_grasps on ``poses`` (default:
    the grasps generated) twice (the second warm), and the sample counts (untimed)."""
    start = time.perf_counter()
    grasps = generate_grasps(hand, obj, positions=trials[0], orientations=trials[1], workers=1, seed=0)
    generate = time.perf_counter() - start
    poses = poses or (grasps.position, grasps.rotation, grasps.joints)
    evaluate = []
    for _ in range(2):
        start = time.perf_counter()
        evaluation = evaluate_grasps(hand, obj, *poses)
        evaluate.append(time.perf_counter() - start)
    counts = {s: len(hand_surface_points(hand, s).local) for s in (0.016, 0.002)}
    meshes = sum(g.mesh is not None for g in hand_collision_geoms(hand))
    return {"generate": generate, "evaluate": evaluate[1], "counts": counts, "meshes": meshes, "poses": poses,
            "evaluation": evaluation, "feasible": int(grasps.feasible.sum()), "trials": len(grasps)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--positions", type=int, default=1)
    parser.add_argument("--orientations", type=int, default=8)
    args = parser.parse_args()
    if not ASSETS.is_dir():
        sys.exit(f"the Shadow Hand meshes are not at {ASSETS}")
    obj = Sphere(radius=0.03, position=(0.0, 0.0, 0.09))
    hand = mesh_hand()
    new = _run(hand, obj, (args.positions, args.orientations))
    patched = (MeshGeometry.surface_samples, MeshGeometry.project)
    MeshGeometry.surface_samples, MeshGeometry.project = _old_samples, _old_project
    try:
        old = _run(mesh_hand(), obj, (args.positions, args.orientations), new["poses"])
    finally:
        MeshGeometry.surface_samples, MeshGeometry.project = patched
    print(f"hand: {len(hand_collision_geoms(hand))} collision geoms, {new['meshes']} of them meshes")
    for label, key in (("coarse samples (16 mm)", 0.016), ("fine samples (2 mm)", 0.002)):
        print(f"{label}: before {old['counts'][key]}, after {new['counts'][key]} "
              f"({old['counts'][key] / new['counts'][key]:.1f}x fewer)")
    for label, key in ((f"generate_grasps, {new['trials']} trials (samples made in it)", "generate"),
                       (f"evaluate_grasps of the {new['trials']} generated grasps (warm)", "evaluate")):
        print(f"{label}: before {old[key]:.2f} s, after {new[key]:.2f} s ({old[key] / new[key]:.1f}x)")
    print(f"feasible of the generated: before {old['feasible']}, after {new['feasible']}")
    a, b = old["evaluation"], new["evaluation"]
    print(f"penetration of the generated grasps, before - after: max {np.max(a.penetration - b.penetration) * 1e3:.2f}"
          f" mm, min {np.min(a.penetration - b.penetration) * 1e3:.2f} mm (before: the ascent left the mesh, and the"
          f" vertices did not cover large triangles)")


if __name__ == "__main__":
    main()
