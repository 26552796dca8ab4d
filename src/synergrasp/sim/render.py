"""Offscreen renders of hands and objects with MuJoCo's renderer (EGL by default, see ``synergrasp/__init__.py``)."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

from synergrasp._validation import check_int
from synergrasp.atomic import atomic_path
from synergrasp.errors import SynergraspError
from synergrasp.objects.base import GraspObject
from synergrasp.robots.model import RobotModel
from synergrasp.sim.scene import OBJECT_BODY, build_scene, mount_pose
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


MAX_IMAGE_SIZE = 8192
"""[px] the largest image side rendered (an 8192 x 8192 RGB image is 200 MB)."""


def offscreen_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """MuJoCo's offscreen renderer of ``model`` at ``width`` x ``height`` [px], each in [1, :data:`MAX_IMAGE_SIZE`]
    (the model's offscreen buffer is grown to fit; :class:`RenderError` without a GL context); the caller closes
    it."""
    width = check_int("width", width, minimum=1, maximum=MAX_IMAGE_SIZE)
    height = check_int("height", height, minimum=1, maximum=MAX_IMAGE_SIZE)
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as error:  # MuJoCo raises plain exceptions from the GL layer
        raise RenderError(
            f"offscreen rendering failed ({' '.join(str(error).split())}); MUJOCO_GL is "
            f"{os.environ.get('MUJOCO_GL')!r}: try MUJOCO_GL=egl or osmesa"
        ) from None


FRAME_AXIS_LENGTH = 0.05
"""[m] length of the palm frame's axes drawn by :func:`draw_frames` (the approach axis: twice this)."""
FRAME_RGBA = {"x": (0.85, 0.15, 0.15, 1.0), "y": (0.15, 0.7, 0.2, 1.0), "z": (0.2, 0.35, 0.9, 1.0),
              "approach": (0.95, 0.8, 0.05, 1.0), "fingertip": (0.85, 0.1, 0.85, 1.0), "contact": (0.1, 0.8, 0.85, 1.0)}
"""Colours of what :func:`draw_frames` draws."""


def draw_frames(scene: mujoco.MjvScene, model: mujoco.MjModel, data: mujoco.MjData, hand: RobotModel) -> int:
    """Add to a visual ``scene`` what the tool takes from the hand's model and sidecar (kinematics of ``data``
    current): the palm site's frame (x red, y green, z blue arrows of :data:`FRAME_AXIS_LENGTH`) and its approach
    axis (yellow, twice as long), a magenta ball at each fingertip site, a cyan one at each contact site. Sites the
    model lacks are skipped. Returns how many geoms were added (as many as ``scene`` has room for)."""
    shapes = []

    def site(name: str | None) -> int:
        return -1 if name is None else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)

    palm = site(hand.palm_site)
    if palm >= 0:
        origin, axes = data.site_xpos[palm], data.site_xmat[palm].reshape(3, 3)
        for k, name in enumerate("xyz"):
            shapes.append(("arrow", origin, origin + FRAME_AXIS_LENGTH * axes[:, k], FRAME_RGBA[name]))
        if hand.approach_axis is not None:
            approach = axes @ np.asarray(hand.approach_axis, dtype=np.float64)
            shapes.append(("arrow", origin, origin + 2 * FRAME_AXIS_LENGTH * approach, FRAME_RGBA["approach"]))
    for kind, names in (("fingertip", hand.fingertip_sites), ("contact", hand.contact_sites)):
        for name in names:
            if site(name) >= 0:
                shapes.append(("ball", data.site_xpos[site(name)], None, FRAME_RGBA[kind]))
    added = 0
    for kind, start, end, rgba in shapes:
        if scene.ngeom >= scene.maxgeom:
            break
        geom = scene.geoms[scene.ngeom]
        size = np.array([0.005 if kind == "ball" else 0.0, 0.0, 0.0])
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, size, np.asarray(start, dtype=np.float64),
                            np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
        if kind == "arrow":
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.004, np.asarray(start, dtype=np.float64),
                                 np.asarray(end, dtype=np.float64))
        scene.ngeom += 1
        added += 1
    return added


class GraspRenderer:
    """Offscreen renders of one hand (and one object) in any number of poses and postures: the scene is compiled
    and the GL context made once (each costs a good part of a second), then every render only moves bodies.

    The scene is :func:`~synergrasp.sim.scene.build_scene`'s studio scene; a render puts the hand's root body at
    ``T_object_root`` and the object at ``T_object`` (its own frame by default) by setting the model's body
    poses, which is what compiling the scene with them would do. Use it as a context manager, or call
    :meth:`close`.

    Args:
        hand: the hand; obj: the object, or None for the hand alone.
        width, height: image size [px]; azimuth, elevation: camera angles [deg] (see :func:`frame_camera`).
    """

    def __init__(self, hand: RobotModel, obj: GraspObject | None = None, *, width: int = 640, height: int = 480,
                 azimuth: float = 135.0, elevation: float = -25.0):
        self.scene = build_scene(hand, obj, studio=True)
        model = self.scene.model
        self.data = mujoco.MjData(model)
        self._root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hand.mount.top)
        self._object = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        # a root body on a free joint is placed by its joint's qpos (the body pose is only its qpos0), any other
        # body by its pose in the model
        joint = int(model.body_jntadr[self._root]) if self._root >= 0 and model.body_jntnum[self._root] else -1
        free = joint >= 0 and model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE
        self._root_qpos = int(model.jnt_qposadr[joint]) if free else None
        self._home = {body: (model.body_pos[body].copy(), model.body_quat[body].copy())
                      for body in (-1 if free else self._root, self._object) if body >= 0}
        self._camera = {"azimuth": azimuth, "elevation": elevation}
        self._renderer = offscreen_renderer(model, width, height)

    def render(self, joints: np.ndarray | None = None, position: np.ndarray | None = None,
               rotation: np.ndarray | None = None, object_position: np.ndarray | None = None,
               object_rotation: np.ndarray | None = None, *, frames: bool = False) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of the hand with joints (nj,) [rad] (default: all zero) at
        ``T_object_root`` = (``position`` (3,) [m], ``rotation`` (3, 3)) (default: the MJCF's root pose), the
        object at (``object_position``, ``object_rotation``) in its own frame (default: the origin); ``frames``:
        with :func:`draw_frames`' palm frame, approach axis, fingertips and contact sites."""
        model, data = self.scene.model, self.data
        if position is not None or rotation is not None:  # the root's pose, as the pose of the body it hangs from
            position, rotation = mount_pose(self.scene.hand, position, rotation)
        for body, pos, R in ((self._root, position, rotation), (self._object, object_position, object_rotation)):
            if body in self._home:
                home_pos, home_quat = self._home[body]
                model.body_pos[body] = home_pos if pos is None else pos
                model.body_quat[body] = home_quat if R is None else matrix_to_quat(np.asarray(R, dtype=np.float64))
        mujoco.mj_resetData(model, data)
        if self._root_qpos is not None and position is not None:
            data.qpos[self._root_qpos:self._root_qpos + 3] = position
        if self._root_qpos is not None and rotation is not None:
            data.qpos[self._root_qpos + 3:self._root_qpos + 7] = matrix_to_quat(np.asarray(rotation, dtype=np.float64))
        if joints is not None:
            self.scene.set_joints(data, np.asarray(joints, dtype=np.float64))
        mujoco.mj_forward(model, data)
        self._renderer.update_scene(data, camera=frame_camera(model, data, **self._camera))
        if frames:
            draw_frames(self._renderer.scene, model, data, self.scene.hand)
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> GraspRenderer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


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
    frames: bool = False,
) -> np.ndarray:
    """Render the hand at ``T_object_root`` with joints (nj,) [rad] (default: all zero) beside the object (one
    image; :class:`GraspRenderer` for many); ``frames``: see :meth:`GraspRenderer.render`."""
    with GraspRenderer(hand, obj, width=width, height=height, azimuth=azimuth, elevation=elevation) as renderer:
        return renderer.render(joints, base_position, base_rotation, frames=frames)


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
    """A grid image of N grasps, one MuJoCo offscreen render each (one :class:`GraspRenderer` for all).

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
    position = np.asarray(position, dtype=np.float64).reshape(-1, 3)
    rotation = np.asarray(rotation, dtype=np.float64).reshape(-1, 3, 3)
    joints = np.asarray(joints, dtype=np.float64).reshape(len(position), hand.nj)
    images = np.empty((len(position), height, width, 3), dtype=np.uint8)
    with GraspRenderer(hand, obj, width=width, height=height, azimuth=azimuth, elevation=elevation) as renderer:
        for index in range(len(position)):
            images[index] = renderer.render(
                joints[index], position[index], rotation[index],
                None if object_position is None else object_position[index],
                None if object_rotation is None else object_rotation[index])
            if success is not None:
                color = SUCCESS_RGB if success[index] else FAILURE_RGB
                images[index, :BORDER], images[index, -BORDER:] = color, color
                images[index, :, :BORDER], images[index, :, -BORDER:] = color, color
    return tile_images(images, columns)
