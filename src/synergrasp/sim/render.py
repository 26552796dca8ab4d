"""Offscreen renders of hands and objects with MuJoCo's renderer (EGL by default, see ``synergrasp/__init__.py``)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from synergrasp.atomic import atomic_path
from synergrasp.errors import SynergraspError
from synergrasp.objects.base import GraspObject
from synergrasp.robots.model import RobotModel
from synergrasp.sim.scene import Scene, build_scene
from synergrasp.spatial import matrix_to_quat


class RenderError(SynergraspError):
    """Offscreen rendering is not available (no EGL/OSMesa context could be made)."""


def frame_camera(model: mujoco.MjModel, data: mujoco.MjData, *, azimuth: float = 135.0, elevation: float = -25.0,
                 margin: float = 1.15) -> mujoco.MjvCamera:
    """A free camera that looks at the centre of every visible geom and fits their bounding spheres in view.

    ``azimuth`` and ``elevation`` are in degrees (MuJoCo's convention); ``margin`` > 1 leaves space around the scene.
    """
    visible = [g for g in range(model.ngeom) if model.geom_group[g] < 3 and model.geom_rgba[g, 3] > 0]
    centers = data.geom_xpos[visible]
    radii = model.geom_rbound[visible]
    low = (centers - radii[:, None]).min(axis=0)
    high = (centers + radii[:, None]).max(axis=0)
    center = 0.5 * (low + high)
    radius = float(np.max(np.linalg.norm(centers - center, axis=1) + radii))
    half_fov = np.deg2rad(model.vis.global_.fovy) / 2
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = center
    camera.distance = margin * radius / np.sin(half_fov)
    camera.azimuth = azimuth
    camera.elevation = elevation
    return camera


def render_scene(scene: Scene, data: mujoco.MjData, *, width: int = 640, height: int = 480,
                 azimuth: float = 135.0, elevation: float = -25.0) -> np.ndarray:
    """(height, width, 3) uint8 RGB image of the scene in state ``data`` (kinematics must be up to date)."""
    try:
        renderer = mujoco.Renderer(scene.model, height=height, width=width)
    except Exception as error:  # MuJoCo raises plain exceptions from the GL layer
        raise RenderError(
            f"offscreen rendering failed ({' '.join(str(error).split())}); MUJOCO_GL is "
            f"{__import__('os').environ.get('MUJOCO_GL')!r}: try MUJOCO_GL=egl or osmesa"
        ) from None
    try:
        renderer.update_scene(data, camera=frame_camera(scene.model, data, azimuth=azimuth, elevation=elevation))
        return renderer.render().copy()
    finally:
        renderer.close()


def render_grasp(
    hand: RobotModel,
    obj: GraspObject | None,
    joints: np.ndarray | None = None,
    *,
    base_position: np.ndarray | None = None,
    base_rotation: np.ndarray | None = None,
    width: int = 640,
    height: int = 480,
    azimuth: float = 135.0,
    elevation: float = -25.0,
) -> np.ndarray:
    """Render the hand at ``T_object_root`` with joints (nj,) [rad] (default: all zero) beside the object."""
    scene = build_scene(hand, obj, base_position=base_position, base_rotation=base_rotation, studio=True)
    data = mujoco.MjData(scene.model)
    if joints is not None:
        scene.set_joints(data, np.asarray(joints, dtype=np.float64))
    mujoco.mj_forward(scene.model, data)
    return render_scene(scene, data, width=width, height=height, azimuth=azimuth, elevation=elevation)


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB image (height, width, 3) uint8 to a PNG file, atomically."""
    import matplotlib.image

    path = Path(path)
    with atomic_path(path) as temporary:
        matplotlib.image.imsave(temporary, image, format="png")
    return path


SUCCESS_RGB = (40, 160, 60)
FAILURE_RGB = (200, 50, 40)
BORDER = 4
"""Border width [px] of a grid cell coloured by the grasp's physics outcome."""


def tile_images(images: np.ndarray, columns: int, background: int = 255) -> np.ndarray:
    """(rows x height, columns x width, 3) uint8 grid of N images (N, height, width, 3), row by row."""
    images = np.asarray(images, dtype=np.uint8)
    count, height, width = images.shape[:3]
    columns = max(1, min(int(columns), count))
    rows = -(-count // columns)
    grid = np.full((rows * height, columns * width, 3), background, dtype=np.uint8)
    for index, image in enumerate(images):
        row, column = divmod(index, columns)
        grid[row * height:(row + 1) * height, column * width:(column + 1) * width] = image
    return grid


def render_grasp_grid(
    hand: RobotModel,
    obj: GraspObject,
    position: np.ndarray,
    rotation: np.ndarray,
    joints: np.ndarray,
    *,
    object_position: np.ndarray | None = None,
    object_rotation: np.ndarray | None = None,
    success: np.ndarray | None = None,
    columns: int = 4,
    width: int = 320,
    height: int = 240,
    azimuth: float = 135.0,
    elevation: float = -25.0,
) -> np.ndarray:
    """A grid image of N grasps, one MuJoCo offscreen render each (one compiled scene and renderer for all).

    Args:
        hand, obj: the hand and the object.
        position: (N, 3) ``p_object_root`` [m]; rotation: (N, 3, 3) ``R_object_root``; joints: (N, nj) [rad].
        object_position, object_rotation: optional (N, 3) [m] and (N, 3, 3) object poses in the object frame, e.g.
            after closing in physics (:attr:`~synergrasp.sim.validate.ValidationResult.object_position`); default
            the object at the origin.
        success: optional (N,) bool; each cell then gets a green (held) or red (failed) border.
        columns: cells per row. width, height: cell size [px].

    Returns:
        (rows x height, columns x width, 3) uint8 RGB image.
    """
    from synergrasp.sim.scene import physics_scene

    position = np.asarray(position, dtype=np.float64).reshape(-1, 3)
    rotation = np.asarray(rotation, dtype=np.float64).reshape(-1, 3, 3)
    joints = np.asarray(joints, dtype=np.float64).reshape(len(position), hand.nj)
    scene = physics_scene(hand, obj, torque_switch=(), studio=True)
    data = mujoco.MjData(scene.model)
    try:
        renderer = mujoco.Renderer(scene.model, height=height, width=width)
    except Exception as error:  # MuJoCo raises plain exceptions from the GL layer
        raise RenderError(f"offscreen rendering failed ({' '.join(str(error).split())}); try MUJOCO_GL=egl or osmesa"
                          ) from None
    images = np.empty((len(position), height, width, 3), dtype=np.uint8)
    try:
        for index in range(len(position)):
            mujoco.mj_resetData(scene.model, data)
            scene.set_base(data, position[index], rotation[index])
            scene.set_joints(data, joints[index])
            if object_position is not None:
                data.qpos[scene.object_qpos:scene.object_qpos + 3] = object_position[index]
            if object_rotation is not None:
                data.qpos[scene.object_qpos + 3:scene.object_qpos + 7] = matrix_to_quat(object_rotation[index])
            mujoco.mj_forward(scene.model, data)
            renderer.update_scene(data, camera=frame_camera(scene.model, data, azimuth=azimuth, elevation=elevation))
            images[index] = renderer.render()
            if success is not None:
                color = SUCCESS_RGB if success[index] else FAILURE_RGB
                images[index, :BORDER], images[index, -BORDER:] = color, color
                images[index, :, :BORDER], images[index, :, -BORDER:] = color, color
    finally:
        renderer.close()
    return tile_images(images, columns)
