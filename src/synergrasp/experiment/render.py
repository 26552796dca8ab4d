"""Offscreen render of a reach-to-grasp state: the hand and the object framed, the arm and table around them."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from synergrasp.experiment.scene import TableScene
from synergrasp.sim.render import offscreen_renderer, save_png

VIEW = {"distance": 0.75, "elevation": -20.0}
"""The camera: distance [m] from the point between palm and object and elevation [deg]; the azimuth is chosen."""
AZIMUTHS = tuple(range(0, 360, 45))
"""[deg] the camera azimuths tried: the one that shows the most of the object is kept (a closed hand can hide it)."""
_PROBE_SIZE = (160, 120)
"""(width, height) of the segmentation renders that choose the azimuth."""


def _camera(scene: TableScene, data: mujoco.MjData, azimuth: float) -> mujoco.MjvCamera:
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = 0.5 * (data.site_xpos[scene.palm_site] + data.xpos[scene.object_body])
    camera.distance, camera.azimuth, camera.elevation = VIEW["distance"], azimuth, VIEW["elevation"]
    return camera


def visible_object_pixels(scene: TableScene, data: mujoco.MjData, azimuths: Sequence[float]) -> np.ndarray:
    """(len(azimuths),) int: how many pixels of a small segmentation render from each azimuth [deg] show the
    object (one offscreen context for all)."""
    renderer = offscreen_renderer(scene.model, *_PROBE_SIZE)
    counts = np.zeros(len(azimuths), dtype=np.int64)
    try:
        renderer.enable_segmentation_rendering()
        for k, azimuth in enumerate(azimuths):
            renderer.update_scene(data, camera=_camera(scene, data, azimuth))
            segmentation = renderer.render()
            ids, kinds = segmentation[..., 0], segmentation[..., 1]
            counts[k] = np.count_nonzero((kinds == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(ids, scene.object_geoms))
    finally:
        renderer.close()
    return counts


def render_reach(scene: TableScene, data: mujoco.MjData, path: str | Path, *, width: int = 640,
                 height: int = 480) -> Path:
    """Write a PNG of ``data``'s state (kinematics current) looking at the palm and the object from the azimuth of
    :data:`AZIMUTHS` that shows the most of the object (the first of equals); return its path."""
    visible = visible_object_pixels(scene, data, AZIMUTHS)
    renderer = offscreen_renderer(scene.model, width, height)
    try:
        renderer.update_scene(data, camera=_camera(scene, data, AZIMUTHS[int(np.argmax(visible))]))
        image = renderer.render().copy()
    finally:
        renderer.close()
    return save_png(np.asarray(image), path)
