"""RGB-D frames of a grasping hand with coloured markers (paper 1's Kinect step), written in the layout of common
RGB-D datasets, and rendered from our human hand model so that tracking can be tested against known answers.

A frames folder::

    color/000000.png    8-bit RGB
    depth/000000.png    16-bit depth along the optical axis, in units of ``depth_scale`` metres (0: no reading)
    intrinsics.json     {"width", "height", "fx", "fy", "cx", "cy" [px], "depth_scale" [m per unit]}
    scene.json          what a session's notes say of the grasp (optional; written by ``demonstrate --rgbd``)

Pixel coordinates: column u, row v, of pixel centres (OpenCV's convention); the camera frame is OpenCV's (x right,
y down, z along the optical axis) [m]. ``scene.json`` holds ``camera_to_object`` (4 x 4, the camera frame in the
object frame), the object spec, grasp type, subject, hand length, the arm recording and the object's global pose, and,
for rendered frames, ``truth``: the marker centres in the camera frame.

Markers (:data:`MARKERS`): a sphere of :data:`MARKER_RADIUS` on each fingertip, centred on the human hand model's tip
site, and three on the palm's face around its palm site, each of its own saturated hue. The renderer draws the hand
only (no object, which in a real session would hide some markers; the tracker reports what it cannot see through its
confidence), from a camera :data:`CAMERA_DISTANCES` from the palm, within :data:`VIEW_CONE` of the palm's normal,
drawn until every marker is in view.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from synergrasp.atomic import atomic_open, atomic_path
from synergrasp.errors import FileFormatError
from synergrasp.robots.human_hand import human_hand_xml
from synergrasp.spatial import axis_angle_matrix

MARKER_RADIUS = 0.006
"""[m] radius of every marker sphere."""
MARKERS = (("thumb_tip", 0.0), ("index_tip", 135.0), ("middle_tip", 270.0), ("ring_tip", 45.0),
           ("little_tip", 180.0), ("palm", 90.0), ("palm_radial", 225.0), ("palm_ulnar", 315.0))
"""(name, hue [deg]) of every marker: the five fingertips, then the palm centre and its radial and ulnar corners, on
the hand model's tip, palm and palm-pad sites. Eight hues 45 degrees apart, neighbours on the hand at least 90
apart (an edge pixel blends two neighbouring markers' colours)."""
FINGERTIP_MARKERS = 5
PALM_SITES = {"palm": "palm", "palm_radial": "palm_pad_5", "palm_ulnar": "palm_pad_3"}
"""The hand model's site under each palm marker (pads 5 and 3: the distal corners, radial and ulnar)."""
CAMERA_DISTANCES = (0.5, 0.8)
"""[m] range of the camera's distance from the palm."""
VIEW_CONE = 120.0
"""[deg] largest angle between the camera's direction from the palm and the palm's normal (a curled hand hides its
fingertips from the palm's side: the camera may look from beside or beyond the fingers)."""
IMAGE_SIZE = (640, 480)
FOVY = 45.0
"""[deg] the rendering camera's vertical field of view."""
INTRINSICS_FILE, SCENE_FILE = "intrinsics.json", "scene.json"
DEPTH_SCALE = 0.001
"""[m] per unit of the 16-bit depth images we write (millimetres, as most RGB-D datasets)."""


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera: image ``width`` x ``height`` [px], focal lengths ``fx``, ``fy`` [px], principal point ``cx``,
    ``cy`` [px, pixel centres], and ``depth_scale`` [m per depth unit]."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    depth_scale: float

    def back_project(self, u: np.ndarray, v: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """(n, 3) [m] camera-frame points of pixels (u, v) at ``depth`` [m] along the optical axis."""
        return np.stack([(u - self.cx) / self.fx * depth, (v - self.cy) / self.fy * depth, depth], axis=-1)


def marked_hand_xml(hand_length: float) -> str:
    """The human hand model with its markers (visual only: they collide with nothing), as MJCF text."""
    from matplotlib.colors import hsv_to_rgb

    spec = mujoco.MjSpec.from_string(human_hand_xml(hand_length))
    for name, hue in MARKERS:
        site = spec.site(PALM_SITES.get(name, name))
        site.parent.add_geom(name=f"marker_{name}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[MARKER_RADIUS, 0, 0],
                             pos=site.pos, rgba=[*hsv_to_rgb([hue / 360.0, 1.0, 1.0]), 1.0], contype=0, conaffinity=0)
    return spec.to_xml()


def write_intrinsics(folder: Path, intrinsics: Intrinsics) -> None:
    with atomic_open(folder / INTRINSICS_FILE) as handle:
        json.dump(vars(intrinsics), handle, indent=1)


def read_intrinsics(folder: str | os.PathLike) -> Intrinsics:
    """The folder's ``intrinsics.json``; FileFormatError naming what is missing or wrong."""
    path = Path(folder) / INTRINSICS_FILE
    try:
        data = json.loads(path.read_text())
        return Intrinsics(int(data["width"]), int(data["height"]), *(float(data[key]) for key in
                                                                       ("fx", "fy", "cx", "cy", "depth_scale")))
    except FileNotFoundError:
        raise FileFormatError(f"{path}: no such file (a frames folder needs its camera intrinsics)") from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as error:
        raise FileFormatError(f"{path}: not camera intrinsics (width, height, fx, fy, cx, cy, depth_scale): "
                              f"{type(error).__name__} {error}") from None


def _look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(3, 3) OpenCV camera axes (columns x right, y down, z forward) looking from ``eye`` at ``target`` with the
    world's z up, as MuJoCo's free camera has them (not for a view straight up or down)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(forward, right), forward], axis=1)


class RgbdRenderer:
    """Colour and depth frames of the marked human hand at one hand length (one compiled model, one GL context)."""

    def __init__(self, hand_length: float, size: tuple[int, int] = IMAGE_SIZE):
        from synergrasp.sim.render import offscreen_renderer

        self.hand_length = float(hand_length)
        self.model = mujoco.MjModel.from_xml_string(marked_hand_xml(hand_length))
        self.model.vis.global_.fovy = FOVY
        self.data = mujoco.MjData(self.model)
        width, height = size
        focal = (height / 2) / np.tan(np.radians(FOVY) / 2)
        self.intrinsics = Intrinsics(width, height, focal, focal, (width - 1) / 2, (height - 1) / 2, DEPTH_SCALE)
        self.renderer = offscreen_renderer(self.model, width, height)
        self.markers = np.array([mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f"marker_{name}")
                                 for name, _ in MARKERS])

    def pose(self, joints: np.ndarray) -> None:
        """The hand's joints [rad] (the frames are in its root frame, the MJCF's world)."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = joints
        mujoco.mj_kinematics(self.model, self.data)

    def _visible(self, camera_position: np.ndarray) -> np.ndarray:
        """(8,) bool, the first geom on the ray from the camera to each marker centre is that marker."""
        visible = np.zeros(len(self.markers), bool)
        geom = np.zeros(1, np.int32)
        for k, marker in enumerate(self.markers):
            centre = self.data.geom_xpos[marker]
            direction = centre - camera_position
            distance = mujoco.mj_ray(self.model, self.data, camera_position, direction / np.linalg.norm(direction),
                                     None, 1, -1, geom)
            visible[k] = distance >= 0 and geom[0] == marker
        return visible

    def camera(self, distance: float, rng: np.random.Generator, attempts: int = 128) -> tuple[np.ndarray, np.ndarray]:
        """A camera pose (position, OpenCV axes) in the hand's root frame, ``distance`` [m] from the palm site, in a
        random direction within :data:`VIEW_CONE` of the palm's normal, drawn until every marker is in view (the
        best view after ``attempts``)."""
        palm = self.data.site("palm")
        centre, normal = palm.xpos.copy(), palm.xmat.reshape(3, 3)[:, 2].copy()
        level = normal - normal[2] * np.array([0.0, 0.0, 1.0])  # the fallback: the palm's normal made level
        level = level / np.linalg.norm(level) if np.linalg.norm(level) > 1e-6 else np.array([1.0, 0.0, 0.0])
        best, best_count = centre + distance * level, -1
        for _ in range(attempts):
            axis = rng.normal(size=3)
            turn = axis_angle_matrix(axis / np.linalg.norm(axis), rng.uniform(0.0, np.radians(VIEW_CONE)))
            view = turn @ normal
            if abs(view[2]) > 0.95:  # MuJoCo's free camera keeps the world's z up: not straight down or up
                continue
            eye = centre + distance * view
            count = int(self._visible(eye).sum())
            if count > best_count:
                best, best_count = eye, count
            if count == len(self.markers):
                break
        return best, _look_at(best, centre)

    def render(self, camera_position: np.ndarray, camera_axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(colour (H, W, 3) uint8, depth (H, W) [m] along the optical axis, 0 where nothing is) from a camera in the
        hand's root frame."""
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        forward = camera_axes[:, 2]
        camera.lookat[:] = camera_position + forward
        camera.distance = 1.0
        camera.azimuth = np.degrees(np.arctan2(forward[1], forward[0]))
        camera.elevation = np.degrees(np.arcsin(np.clip(forward[2], -1.0, 1.0)))
        self.renderer.update_scene(self.data, camera)
        colour = self.renderer.render().copy()
        self.renderer.enable_depth_rendering()
        self.renderer.update_scene(self.data, camera)
        depth = self.renderer.render().copy()
        self.renderer.disable_depth_rendering()
        depth[depth >= 0.99 * self.model.vis.map.zfar * self.model.stat.extent] = 0.0  # the far plane: no reading
        return colour, depth

    def close(self) -> None:
        self.renderer.close()


def write_frame(folder: Path, index: int, colour: np.ndarray, depth: np.ndarray, depth_scale: float) -> None:
    """Frame ``index`` as ``color/NNNNNN.png`` and ``depth/NNNNNN.png`` (16-bit units of ``depth_scale``)."""
    from PIL import Image

    for name, image in (("color", Image.fromarray(colour, "RGB")),
                        ("depth", Image.fromarray(np.round(depth / depth_scale).astype(np.uint16)))):
        (folder / name).mkdir(parents=True, exist_ok=True)
        with atomic_path(folder / name / f"{index:06d}.png") as temporary:
            image.save(temporary, format="PNG")


def read_frames(folder: str | os.PathLike) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every (colour (H, W, 3) uint8, depth (H, W) [m]) frame of a frames folder, in name order; FileFormatError
    for a missing or mismatched image."""
    from PIL import Image, UnidentifiedImageError

    folder = Path(folder)
    intrinsics = read_intrinsics(folder)
    colours = sorted((folder / "color").glob("*.png"))
    if not colours:
        raise FileFormatError(f"{folder}: no color/*.png frames")
    frames = []
    for path in colours:
        depth_path = folder / "depth" / path.name
        try:
            colour = np.asarray(Image.open(path).convert("RGB"))
            depth = np.asarray(Image.open(depth_path), dtype=np.float64) * intrinsics.depth_scale
        except FileNotFoundError:
            raise FileFormatError(f"{depth_path}: no such file (every colour frame needs its depth frame)") from None
        except (UnidentifiedImageError, OSError) as error:
            raise FileFormatError(f"{path} or {depth_path}: not a PNG image ({error})") from None
        if colour.shape[:2] != (intrinsics.height, intrinsics.width) or depth.shape != colour.shape[:2]:
            raise FileFormatError(f"{path}: {colour.shape[1]} x {colour.shape[0]} colour, {depth.shape[1]} x "
                                  f"{depth.shape[0]} depth, intrinsics say {intrinsics.width} x {intrinsics.height}")
        frames.append((colour, depth))
    return frames


def write_rgbd_grasp(folder: Path, renderer: RgbdRenderer, joints: np.ndarray, palm_position: np.ndarray,
                     palm_rotation: np.ndarray, scene: dict, rng: np.random.Generator) -> None:
    """One grasp's frames folder: the marked hand at ``joints`` [rad] with its palm site at ``palm_position`` [m],
    ``palm_rotation`` in the object frame, seen from a camera :data:`CAMERA_DISTANCES` away; ``scene.json`` gets
    ``scene`` with the camera pose and the truth (marker centres in the camera frame, fingertips and palm in the
    object frame)."""
    from synergrasp.spatial import matrix_to_quat

    renderer.pose(joints)
    eye, axes = renderer.camera(float(rng.uniform(*CAMERA_DISTANCES)), rng)
    colour, depth = renderer.render(eye, axes)
    folder.mkdir(parents=True, exist_ok=True)
    write_frame(folder, 0, colour, depth, renderer.intrinsics.depth_scale)
    write_intrinsics(folder, renderer.intrinsics)
    palm = renderer.data.site("palm")
    root_rotation = palm_rotation @ palm.xmat.reshape(3, 3).T  # root frame in the object frame
    root_position = palm_position - root_rotation @ palm.xpos
    camera_to_object = np.eye(4)
    camera_to_object[:3, :3], camera_to_object[:3, 3] = root_rotation @ axes, root_rotation @ eye + root_position
    markers = renderer.data.geom_xpos[renderer.markers]
    tips = renderer.data.geom_xpos[renderer.markers[:FINGERTIP_MARKERS]] @ root_rotation.T + root_position
    truth = {"markers_camera": ((markers - eye) @ axes).tolist(), "fingertips_object": tips.tolist(),
             "palm_position_object": np.asarray(palm_position).tolist(),
             "palm_quaternion_object": matrix_to_quat(palm_rotation).tolist()}
    with atomic_open(folder / SCENE_FILE) as handle:
        json.dump({**scene, "camera_to_object": camera_to_object.tolist(), "truth": truth}, handle, indent=1)
