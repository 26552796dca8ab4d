"""RGB-D frames of the marked human hand (``demonstrate --rgbd``) and the marker tracker (``track``): known answers
(a sphere's centre from its front surface, MuJoCo's own camera model and colours), fingertip accuracy against the rendered
truth, the whole chain through ``map`` against the error-free demonstrations, and bad frames folders."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.demonstration.rgbd import CAMERA_DISTANCES, MARKER_RADIUS, read_frames, read_intrinsics
from synergrasp.demonstration.tracking import _hsv, _sphere_centre, track_folder
from synergrasp.io.demonstration import read_hand_recording, write_hand_recording
from synergrasp.io.robot_grasps import read_robot_grasps

DEMONSTRATIONS = 10


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """Demonstrations with their RGB-D frames, and the tracker's hand file of them."""
    root = tmp_path_factory.mktemp("rgbd")
    assert main(["demonstrate", "--out", str(root / "demo"), "--subjects", "2", "--seed", "3", "--demonstrations",
                 str(DEMONSTRATIONS), "--rgbd", "--quiet"]) == 0
    (root / "tracked").mkdir()
    assert main(["track", str(root / "demo" / "rgbd"), "--out", str(root / "tracked" / "hand_demonstrations.h5"),
                 "--json"]) == 0
    return root


def _scenes(root: Path) -> list[dict]:
    return [json.loads((root / "demo" / "rgbd" / f"{k:03d}" / "scene.json").read_text())
            for k in range(DEMONSTRATIONS)]


def test_a_sphere_centre_is_found_from_its_front_cap():
    centre = np.array([0.02, -0.03, 0.6])
    directions = np.random.default_rng(1).normal(size=(200, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    front = directions[directions[:, 2] < -0.3]  # the part a camera at the origin sees
    np.testing.assert_allclose(_sphere_centre(centre + MARKER_RADIUS * front, MARKER_RADIUS), centre, atol=1e-9)


def test_frames_hold_what_was_rendered_and_the_markers_project_onto_their_colours(session):
    folder = session / "demo" / "rgbd" / "000"
    intrinsics = read_intrinsics(folder)
    [(colour, depth)] = read_frames(folder)
    truth = np.array(_scenes(session)[0]["truth"]["markers_camera"])
    assert colour.shape == (intrinsics.height, intrinsics.width, 3) and depth.max() < 2.0
    u = np.rint(intrinsics.fx * truth[:, 0] / truth[:, 2] + intrinsics.cx).astype(int)
    v = np.rint(intrinsics.fy * truth[:, 1] / truth[:, 2] + intrinsics.cy).astype(int)
    hue, saturation, _ = _hsv(colour[v, u][None])
    from synergrasp.demonstration.rgbd import MARKERS

    visible = depth[v, u] > 0
    expected = np.array([h for _, h in MARKERS])
    difference = np.abs((hue[0] - expected + 180) % 360 - 180)
    assert np.all((difference[visible] < 20) & (saturation[0][visible] > 0.5))  # MuJoCo's camera is our pinhole
    # depth is along the optical axis to the marker's front: its centre's depth less a radius, to the millimetre
    np.testing.assert_allclose(depth[v, u][visible], truth[visible, 2] - MARKER_RADIUS, atol=1.5e-3)


def test_the_tracker_finds_the_fingertips_to_a_few_millimetres_at_half_a_metre_and_more(session):
    errors, distances = [], []
    for k, scene in enumerate(_scenes(session)):
        tracked = track_folder(session / "demo" / "rgbd" / f"{k:03d}", scene["hand_length"])
        truth = np.array(scene["truth"]["markers_camera"])
        seen = tracked.confidence[:5] > 0
        errors += list(np.linalg.norm(tracked.markers[:5] - truth[:5], axis=1)[seen])
        distances.append(np.linalg.norm(truth.mean(axis=0)))
    assert CAMERA_DISTANCES[0] - 0.05 <= min(distances) and max(distances) <= CAMERA_DISTANCES[1] + 0.05
    assert np.mean(errors) <= 0.010 and len(errors) >= 0.9 * 5 * DEMONSTRATIONS
    tracked = read_hand_recording(session / "tracked" / "hand_demonstrations.h5")
    assert tracked.tracking_confidence.shape == (len(tracked), 6)
    assert np.all((tracked.tracking_confidence > 0) & (tracked.tracking_confidence <= 1))


@pytest.mark.slow
def test_demonstrate_rgbd_track_map_maps_as_well_as_the_error_free_demonstrations(session):
    demo = read_hand_recording(session / "demo" / "hand_demonstrations.h5")
    tracked = read_hand_recording(session / "tracked" / "hand_demonstrations.h5")
    # the grasps the tracker saw whole (a grasp with a marker hidden in every frame is left out), error-free
    kept = [demo.arm_recording.index(Path(name).name) for name in tracked.arm_recording]
    assert len(kept) >= DEMONSTRATIONS - 2
    demo, scenes = demo.select(kept), [_scenes(session)[k] for k in kept]
    truth = replace(demo, fingertips=np.array([s["truth"]["fingertips_object"] for s in scenes]),
                    palm_position=np.array([s["truth"]["palm_position_object"] for s in scenes]),
                    palm_quaternion=np.array([s["truth"]["palm_quaternion_object"] for s in scenes]),
                    arm_recording=tuple(f"../demo/{name}" for name in demo.arm_recording))
    (session / "truth").mkdir()
    write_hand_recording(session / "truth" / "hand_demonstrations.h5", truth)
    mapped = {}
    for name in ("truth", "tracked"):
        assert main(["map", str(session / name), "--out", str(session / f"{name}.h5"), "--workers", "2"]) == 0
        mapped[name] = read_robot_grasps(session / f"{name}.h5").columns
    for error in ("fingertip_error", "palm_position_error_human_like", "palm_orientation_error_human_like"):
        assert np.mean(mapped["tracked"][error]) <= 1.2 * np.mean(mapped["truth"][error]), error


def test_bad_frames_folders_give_one_line(session, tmp_path, capsys):
    folder = tmp_path / "frames"
    shutil.copytree(session / "demo" / "rgbd" / "000", folder)
    (folder / "intrinsics.json").write_text('{"width": 640}')
    assert main(["track", str(folder), "--out", str(tmp_path / "h.h5")]) == 2
    assert "not camera intrinsics" in capsys.readouterr().err
    shutil.copy(session / "demo" / "rgbd" / "000" / "intrinsics.json", folder / "intrinsics.json")
    (folder / "depth" / "000000.png").unlink()
    assert main(["track", str(folder), "--out", str(tmp_path / "h.h5")]) == 2
    error = capsys.readouterr().err
    assert "every colour frame needs its depth frame" in error and error.count("\n") == 1
    assert main(["track", str(tmp_path / "nowhere"), "--out", str(tmp_path / "h.h5")]) == 2
    assert not (tmp_path / "h.h5").exists()
