"""Grasp renders for figures: one GraspRenderer for all images against a compiled scene and GL context per image.

Usage: MUJOCO_GL=egl python benchmarks/bench_render.py [--images 12] [--width 320] [--height 240]

The images are the trials of a short generation run of the Barrett hand on the spray flask (the baseline is
what ``render_grasp`` does for one image: compile the scene with the pose, make a context, render, close).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from synergrasp.generate import generate_grasps
from synergrasp.objects import get_object
from synergrasp.robots import load_robot
from synergrasp.sim.render import GraspRenderer, render_grasp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=12)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    args = parser.parse_args()
    hand, obj = load_robot("barrett"), get_object("spray_flask")
    grasps = generate_grasps(hand, obj, positions=1, orientations=args.images, workers=1, hand_name="barrett")
    size = {"width": args.width, "height": args.height}
    render_grasp(hand, obj, grasps.joints[0], **size)  # imports and the first context, outside both timings
    start = time.perf_counter()
    fresh = [render_grasp(hand, obj, grasps.joints[k], base_position=grasps.position[k],
                          base_rotation=grasps.rotation[k], **size) for k in range(len(grasps))]
    per_image = time.perf_counter() - start
    start = time.perf_counter()
    with GraspRenderer(hand, obj, **size) as renderer:
        reused = [renderer.render(grasps.joints[k], grasps.position[k], grasps.rotation[k])
                  for k in range(len(grasps))]
    shared = time.perf_counter() - start
    differing = max(float(np.mean(a != b)) for a, b in zip(fresh, reused))
    print(f"{len(grasps)} renders of {args.width} x {args.height}: a scene and context per image "
          f"{per_image / len(grasps):.3f} s/image, one GraspRenderer {shared / len(grasps):.3f} s/image "
          f"({per_image / shared:.1f}x); largest fraction of differing pixel values {differing:.4f}")


if __name__ == "__main__":
    main()
