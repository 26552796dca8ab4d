"""Fingertips and palm from RGB-D frames of a hand wearing coloured markers (:mod:`synergrasp.demonstration.rgbd`):
``synergrasp track``.

Why markers: they are what paper 1's era used with a Kinect, they need no learned model (nothing to download, the same
answer on every machine), and their geometry is known, so the tracker's error can be measured against rendered
frames. A hand-landmark network (MediaPipe's, for one) would track bare hands, but it ships as a large binary wheel,
guesses depth from one image, and gives landmarks that are not the fingertip surfaces a robot hand is mapped to.

Per frame and marker: the pixels of the marker's hue (within :data:`HUE_TOLERANCE`, saturated and lit, with a depth
reading) form blobs; the largest is the marker. Its pixels within a radius of its median depth (an edge pixel's
colour is the marker's but its depth may be a surface behind or in front), back-projected, lie on the marker's surface,
so the marker centre is the least-squares centre of a sphere of the known radius through them (the depth of a blob's
pixels alone would put it a radius short). Confidence: the blob's pixel count over the count a
whole marker at that depth would cover, at most 1; 0 for a marker not seen. Over the frames of a folder, each
marker's centre is the confidence-weighted mean. The palm's pose comes from its three markers (the rigid fit of their
layout on the hand model, Kabsch), its confidence is the least of theirs.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from synergrasp.demonstration.rgbd import (
    FINGERTIP_MARKERS,
    MARKER_RADIUS,
    MARKERS,
    PALM_SITES,
    SCENE_FILE,
    Intrinsics,
    marked_hand_xml,
    read_frames,
    read_intrinsics,
)
from synergrasp.errors import FileFormatError
from synergrasp.io.recording import HandRecording
from synergrasp.spatial import matrix_to_quat

HUE_TOLERANCE = 20.0
"""[deg] largest hue difference of a marker pixel from its marker's hue."""
MIN_SATURATION, MIN_VALUE = 0.5, 0.08
"""A marker pixel is at least this saturated and this bright (skin, background and shadows are not)."""
MIN_PIXELS = 6
"""A blob smaller than this is no marker."""


@dataclass(frozen=True)
class TrackedHand:
    """What the tracker saw in one frames folder, in the camera frame (OpenCV's) [m].

    Attributes:
        markers: (8, 3) marker centres (:data:`~synergrasp.demonstration.rgbd.MARKERS` order), NaN where unseen.
        confidence: (8,) in [0, 1].
        palm_position: (3,) the palm site; palm_rotation: (3, 3) its axes (NaN when a palm marker is unseen).
    """

    markers: np.ndarray
    confidence: np.ndarray
    palm_position: np.ndarray
    palm_rotation: np.ndarray


def _hsv(colour: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue [deg], saturation and value of an RGB uint8 image (matplotlib's conversion)."""
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(colour / 255.0)
    return 360.0 * hsv[..., 0], hsv[..., 1], hsv[..., 2]


def _sphere_centre(points: np.ndarray, radius: float) -> np.ndarray:
    """The centre of a sphere of ``radius`` through ``points`` (n, 3) seen from the origin (Gauss-Newton on
    sum (|p - c| - r)^2, started a radius behind their mean along the line of sight)."""
    mean = points.mean(axis=0)
    centre = mean + radius * mean / np.linalg.norm(mean)
    for _ in range(20):
        offsets = centre - points
        lengths = np.linalg.norm(offsets, axis=1)
        residual = lengths - radius
        jacobian = offsets / lengths[:, None]
        step, *_ = np.linalg.lstsq(jacobian, -residual, rcond=None)
        centre = centre + step
        if np.linalg.norm(step) < 1e-7:
            break
    return centre


def detect_markers(colour: np.ndarray, depth: np.ndarray, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """(8, 3) marker centres [m, camera frame] (NaN where unseen) and (8,) confidence in one frame; ``depth`` [m]
    along the optical axis, 0 without a reading."""
    from scipy import ndimage

    hue, saturation, value = _hsv(colour)
    candidate = (saturation > MIN_SATURATION) & (value > MIN_VALUE) & (depth > 0)
    centres = np.full((len(MARKERS), 3), np.nan)
    confidence = np.zeros(len(MARKERS))
    for k, (_, marker_hue) in enumerate(MARKERS):
        near_hue = np.abs((hue - marker_hue + 180.0) % 360.0 - 180.0) < HUE_TOLERANCE
        labels, count = ndimage.label(candidate & near_hue)
        if count == 0:
            continue
        sizes = np.bincount(labels.ravel())[1:]
        blob = labels == 1 + int(np.argmax(sizes))
        if blob.sum() < MIN_PIXELS:
            continue
        v, u = np.nonzero(blob)
        z = depth[v, u]
        front = np.abs(z - np.median(z)) <= MARKER_RADIUS  # an edge pixel's depth may be a surface behind or before
        if front.sum() < MIN_PIXELS:
            continue
        points = intrinsics.back_project(u[front].astype(float), v[front].astype(float), z[front])
        centre = _sphere_centre(points, MARKER_RADIUS)
        residual = np.abs(np.linalg.norm(points - centre, axis=1) - MARKER_RADIUS)
        inliers = residual < 0.3 * MARKER_RADIUS  # edge pixels whose depth is the background's or the hand's
        if inliers.sum() >= MIN_PIXELS and not inliers.all():
            centre = _sphere_centre(points[inliers], MARKER_RADIUS)
        expected = np.pi * (intrinsics.fx * MARKER_RADIUS / centre[2]) ** 2
        centres[k], confidence[k] = centre, min(1.0, blob.sum() / expected)
    return centres, confidence


@lru_cache(maxsize=32)
def palm_marker_layout(hand_length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three palm markers' centres (3, 3) [m] in the hand model's root frame, and its palm site's position (3,)
    and axes (3, 3) there (computed once per hand length; read-only)."""
    model = mujoco.MjModel.from_xml_string(marked_hand_xml(hand_length))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    layout = (np.array([data.geom(f"marker_{name}").xpos for name in PALM_SITES]), data.site("palm").xpos.copy(),
              data.site("palm").xmat.reshape(3, 3).copy())
    for array in layout:
        array.flags.writeable = False
    return layout


def _rigid_fit(model_points: np.ndarray, observed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t with observed ~ R model + t (Kabsch)."""
    model_mean, observed_mean = model_points.mean(axis=0), observed.mean(axis=0)
    u, _, vt = np.linalg.svd((observed - observed_mean).T @ (model_points - model_mean))
    turn = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
    return turn, observed_mean - turn @ model_mean


def track_folder(folder: str | os.PathLike, hand_length: float) -> TrackedHand:
    """The markers of every frame of a frames folder, combined (see the module docstring); the palm's pose from the
    palm markers' layout on the hand of ``hand_length`` [m]."""
    intrinsics = read_intrinsics(folder)
    seen = [detect_markers(colour, depth, intrinsics) for colour, depth in read_frames(folder)]
    centres = np.array([s[0] for s in seen])
    weights = np.array([s[1] for s in seen])
    total = weights.sum(axis=0)
    markers = np.full((len(MARKERS), 3), np.nan)
    found = total > 0
    markers[found] = (np.nan_to_num(centres[:, found]) * weights[:, found, None]).sum(axis=0) / total[found, None]
    confidence = weights.mean(axis=0)
    palm = slice(FINGERTIP_MARKERS, None)
    layout, palm_site, palm_axes = palm_marker_layout(hand_length)
    if found[palm].all():
        turn, shift = _rigid_fit(layout, markers[palm])
        palm_position, palm_rotation = turn @ palm_site + shift, turn @ palm_axes
    else:
        palm_position, palm_rotation = np.full(3, np.nan), np.full((3, 3), np.nan)
    return TrackedHand(markers, confidence, palm_position, palm_rotation)


SCENE_KEYS = ("camera_to_object", "object", "family", "dimensions", "grasp", "hand_length")
"""What ``scene.json`` must say (optional: ``subject``, ``arm_recording``, ``object_position_global``,
``object_quaternion_global``)."""


def _scene(folder: Path) -> dict:
    path = folder / SCENE_FILE
    try:
        scene = json.loads(path.read_text())
        missing = [key for key in SCENE_KEYS if key not in scene]
        if missing:
            raise KeyError(", ".join(missing))
        scene["camera_to_object"] = np.asarray(scene["camera_to_object"], dtype=np.float64).reshape(4, 4)
    except FileNotFoundError:
        raise FileFormatError(f"{path}: no such file (the grasp's object, grasp type, hand length and camera pose "
                              "in the object frame)") from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as error:
        raise FileFormatError(f"{path}: not a scene description ({type(error).__name__} {error})") from None
    return scene


def tracked_recording(folders: list[Path], out_folder: Path) -> tuple[HandRecording, dict[Path, list[str]]]:
    """The hand demonstrations tracked in ``folders`` (one frames folder per grasp, each with its ``scene.json``),
    in the object frame, arm recordings named relative to ``out_folder`` (where the hand file goes); and the folders
    left out, with the markers seen in none of their frames. FileFormatError when every folder is left out."""
    scenes, tips, palm_p, palm_R, confidence, kept, left_out = [], [], [], [], [], [], {}
    for folder in folders:
        scene = _scene(folder)
        tracked = track_folder(folder, float(scene["hand_length"]))
        unseen = [name for (name, _), seen in zip(MARKERS, tracked.confidence) if seen == 0]
        if unseen:
            left_out[folder] = unseen
            continue
        kept.append(folder)
        rotation, shift = scene["camera_to_object"][:3, :3], scene["camera_to_object"][:3, 3]
        scenes.append(scene)
        tips.append(tracked.markers[:FINGERTIP_MARKERS] @ rotation.T + shift)
        palm_p.append(rotation @ tracked.palm_position + shift)
        palm_R.append(rotation @ tracked.palm_rotation)
        confidence.append(np.append(tracked.confidence[:FINGERTIP_MARKERS],
                                    tracked.confidence[FINGERTIP_MARKERS:].min()))

    if not kept:
        raise FileFormatError(f"no frames folder shows every marker: {', '.join(map(str, left_out))}")

    def arm(scene: dict, folder: Path) -> str:
        name = scene.get("arm_recording", "")
        return os.path.relpath(folder / name, out_folder) if name else ""

    return HandRecording(
        object_spec=tuple(s["object"] for s in scenes), object_family=tuple(s["family"] for s in scenes),
        object_dimensions=np.array([s["dimensions"] for s in scenes], dtype=np.float64),
        grasp_type=tuple(s["grasp"] for s in scenes), fingertips=np.array(tips), palm_position=np.array(palm_p),
        palm_quaternion=matrix_to_quat(np.array(palm_R)),
        subject=np.array([int(s.get("subject", 0)) for s in scenes], dtype=np.int64),
        hand_length=np.array([float(s["hand_length"]) for s in scenes]),
        object_position_global=np.array([s.get("object_position_global", [0.0, 0.0, 0.0]) for s in scenes], float),
        object_quaternion_global=np.array([s.get("object_quaternion_global", [1.0, 0.0, 0.0, 0.0]) for s in scenes],
                                          float),
        arm_recording=tuple(arm(s, f) for s, f in zip(scenes, kept)), tracking_confidence=np.array(confidence),
    ), left_out
