"""Meshes as they come: repair of what can be repaired, winding numbers for what stays open or has several shells,
objects described by the MJCF or URDF they ship with, the shared YCB scans through generate and validate, and
object paths stored relative to the file that names them."""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np
import pytest
import trimesh

from synergrasp.cli import main
from synergrasp.errors import MeshError
from synergrasp.grasp.record import GraspSet
from synergrasp.io import read_grasps, write_grasps
from synergrasp.io.paths import is_path_spec, resolved_spec, stored_spec
from synergrasp.objects import get_object
from synergrasp.objects.mesh import Mesh
from synergrasp.objects.winding import WindingNumber, solid_angles
from synergrasp.robots import load_robot

YCB = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "objects" / "ycb"
RADIUS, HEIGHT = 0.03, 0.1


def _brute_force_winding(vertices, faces, points):
    corners = np.asarray(vertices)[np.asarray(faces)].transpose(1, 2, 0)  # (corner, axis, triangle)
    return solid_angles(points[:, None], corners).sum(axis=1) / (4 * np.pi)


def _open_cylinder():
    """A closed cylinder (radius RADIUS, height HEIGHT, centred) with its top cap removed."""
    cylinder = trimesh.creation.cylinder(radius=RADIUS, height=HEIGHT, sections=48)
    return cylinder.vertices, cylinder.faces[cylinder.face_normals[:, 2] < 0.5]


def _box_sdf(points, half):
    q = np.abs(points) - half
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


@pytest.mark.parametrize("shape", ["sphere", "open cylinder"])
def test_the_winding_number_tree_agrees_with_the_sum_of_every_solid_angle(shape):
    if shape == "sphere":
        sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
        vertices, faces = sphere.vertices, sphere.faces
    else:
        vertices, faces = _open_cylinder()
    points = np.random.default_rng(0).uniform(-0.08, 0.08, (400, 3))
    exact = _brute_force_winding(vertices, faces, points)
    np.testing.assert_allclose(WindingNumber(vertices, faces)(points), exact, atol=0.02)
    if shape == "sphere":  # 1 inside a closed surface, 0 outside
        radius = np.linalg.norm(points, axis=1)
        np.testing.assert_allclose(exact[radius < 0.045], 1.0, atol=1e-9)
        np.testing.assert_allclose(exact[radius > 0.055], 0.0, atol=1e-9)


def test_an_open_surface_is_the_solid_its_winding_number_encloses():
    vertices, faces = _open_cylinder()
    mesh = Mesh(vertices, faces, source="open cylinder")
    assert not mesh.closed and any("winding number" in repair for repair in mesh.repairs)
    # the distance is to the surface there is; the sign says inside the can, hole and all
    points = np.array([[0.0, 0.0, 0.0], [0.029, 0.0, 0.0], [0.031, 0.0, 0.0], [0.0, 0.0, -0.051],
                       [0.0, 0.0, 0.06], [0.02, 0.0, 0.045]])
    expected = np.array([-0.03, -0.001, 0.001, 0.001, np.hypot(0.01, RADIUS), -0.01])
    np.testing.assert_allclose(mesh.signed_distance(points), expected, atol=2e-4)  # 48 sides: 0.2 mm off a circle
    assert mesh.volume == pytest.approx(np.pi * RADIUS ** 2 * HEIGHT, rel=0.03)
    np.testing.assert_allclose(mesh.center_of_mass, 0.0, atol=1e-3)


def test_objects_show_reports_what_was_made_of_a_mesh(tmp_path, capsys):
    vertices, faces = _open_cylinder()
    trimesh.Trimesh(vertices, faces).export(tmp_path / "can.stl")
    assert main(["objects", "--show", str(tmp_path / "can.stl"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["closed"] is False and any("winding number" in repair for repair in report["repairs"])
    assert report["volume_m3"] == pytest.approx(np.pi * RADIUS ** 2 * HEIGHT, rel=0.03)
    assert "CoACD" in report["collision"] and report["size_m"] == pytest.approx([0.06, 0.06, 0.1], abs=1e-3)


def test_a_zero_volume_sliver_is_dropped_and_the_rest_is_exact():
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    base = len(box.vertices)
    sliver_vertices = np.array([[0.05, 0.0, 0.0], [0.06, 0.0, 0.0], [0.05, 0.01, 0.0]])
    sliver_faces = np.array([[0, 1, 2], [1, 0, 2]]) + base  # the same triangle in both orientations
    mesh = Mesh(np.vstack([box.vertices, sliver_vertices]), np.vstack([box.faces, sliver_faces]), source="sliver")
    assert mesh.closed and any(repair.startswith("dropped") for repair in mesh.repairs)
    points = np.random.default_rng(1).uniform(-0.07, 0.07, (500, 3))
    np.testing.assert_allclose(mesh.signed_distance(points), _box_sdf(points, [0.05, 0.03, 0.02]), atol=1e-9)
    assert mesh.volume == pytest.approx(0.1 * 0.06 * 0.04, rel=1e-9)


def test_overlapping_shells_are_their_union():
    first = trimesh.creation.box(extents=(0.1, 0.04, 0.04))
    second = trimesh.creation.box(extents=(0.04, 0.04, 0.1))  # a cross: the two overlap in the middle
    both = trimesh.util.concatenate([first, second])
    mesh = Mesh(both.vertices, both.faces, source="cross")
    assert mesh.closed and any("2 closed shells" in repair for repair in mesh.repairs)
    # inside both (near the first box's top face, which lies inside the second box) is inside
    points = np.array([[0.0, 0.0, 0.019], [0.0, 0.0, 0.021], [0.04, 0.0, 0.021], [0.0, 0.0, 0.049]])
    union = np.minimum(_box_sdf(points, [0.05, 0.02, 0.02]), _box_sdf(points, [0.02, 0.02, 0.05]))
    assert np.all(np.sign(mesh.signed_distance(points)) == np.sign(union))
    assert mesh.volume == pytest.approx(2 * 0.1 * 0.04 * 0.04 - 0.04 ** 3, rel=0.06)  # a 32^3 grid of 3 mm cells


def test_a_surface_that_encloses_nothing_is_refused_with_the_reason():
    square = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.1, 0.0], [0.0, 0.1, 0.0]])
    with pytest.raises(MeshError, match="encloses no volume"):
        Mesh(square, np.array([[0, 1, 2], [0, 2, 3]]), source="a flat square")


def test_an_object_mjcf_and_urdf_give_the_body_its_surface_and_its_collision_pieces(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.03)
    sphere.export(tmp_path / "visual.obj")
    (tmp_path / "object.xml").write_text(
        '<mujoco><asset><mesh name="visual" file="visual.obj"/></asset><worldbody>'
        '<geom type="plane" size="1 1 0.1"/>'
        '<body name="ball" pos="0.5 0.2 0.1" euler="0 0 90"><freejoint/>'
        '<geom type="mesh" mesh="visual" pos="0.01 0 0" contype="0" conaffinity="0"/>'
        '<geom type="box" size="0.02 0.02 0.02" pos="0.01 0 0"/></body></worldbody></mujoco>')
    (tmp_path / "object.urdf").write_text(
        '<robot name="ball"><link name="base">'
        '<visual><origin xyz="0.01 0 0"/><geometry><mesh filename="package://assets/visual.obj"/></geometry></visual>'
        '<collision><origin xyz="0.01 0 0"/><geometry><box size="0.04 0.04 0.04"/></geometry></collision>'
        '</link></robot>')
    for name in ("object.xml", "object.urdf"):
        obj = get_object(f"{tmp_path / name}?scale=2")
        # the body frame is the object frame: the sphere 1 cm along the body's x, all doubled
        assert obj.signed_distance(np.array([[0.02, 0.0, 0.0]]))[0] == pytest.approx(-0.06, abs=2e-3)
        np.testing.assert_allclose(obj.aabb.center, [0.02, 0.0, 0.0], atol=1e-9)
        pieces = obj.mujoco_geoms()
        assert len(pieces) == 1
        np.testing.assert_allclose(np.ptp(pieces[0].vertices, axis=0), 0.08, atol=1e-9)
    # a URDF origin's rpy turns about the fixed axes: yaw 90 degrees puts a box's x extent along y
    (tmp_path / "turned.urdf").write_text(
        '<robot name="bar"><link name="base"><collision><origin xyz="0 0 0.01" rpy="0 0 1.5707963267948966"/>'
        '<geometry><box size="0.06 0.02 0.01"/></geometry></collision></link></robot>')
    bar = get_object(str(tmp_path / "turned.urdf"))
    np.testing.assert_allclose(bar.aabb.lower, [-0.01, -0.03, 0.005], atol=1e-9)
    np.testing.assert_allclose(bar.aabb.upper, [0.01, 0.03, 0.015], atol=1e-9)
    (tmp_path / "two.urdf").write_text('<robot name="x"><link name="a"><visual><geometry><box size="1 1 1"/>'
                                      '</geometry></visual></link><link name="b"><visual><geometry>'
                                      '<box size="1 1 1"/></geometry></visual></link></robot>')
    with pytest.raises(MeshError, match="exactly one link"):
        get_object(str(tmp_path / "two.urdf"))


@pytest.mark.skipif(not YCB.is_dir(), reason="the shared ecosystem objects are not on this machine")
@pytest.mark.parametrize("name", ["005_tomato_soup_can", "006_mustard_bottle"])
def test_the_shared_ycb_scans_load_as_shipped(name):
    obj = get_object(str(YCB / name / f"{name}.obj"))
    assert obj.closed and obj.repairs  # their zero-volume slivers dropped
    raw = trimesh.load(YCB / name / f"{name}.obj", force="mesh", skip_materials=True)
    np.testing.assert_allclose(obj.aabb.lower, raw.bounds[0], atol=1e-9)
    assert obj.signed_distance(obj.center_of_mass[None])[0] < -0.02


@pytest.mark.skipif(not YCB.is_dir(), reason="the shared ecosystem objects are not on this machine")
@pytest.mark.parametrize("name", ["005_tomato_soup_can", "006_mustard_bottle"])
def test_generate_and_validate_run_on_a_shipped_ycb_scan(tmp_path, capsys, name):
    mesh = YCB / name / f"{name}.obj"
    out = tmp_path / f"{name}.h5"
    assert main(["generate", "--hand", "barrett", "--object", str(mesh), "--positions", "1", "--orientations", "6",
                 "--restarts", "1", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    assert "note:" in capsys.readouterr().err  # what was repaired is said
    grasps = read_grasps(out)
    assert len(grasps) == 6 and grasps.feasible.any()
    assert main(["validate", str(out), "--at-grasp", "--no-hold", "--workers", "1", "--quiet"]) == 0
    assert read_grasps(out).success is not None
    capsys.readouterr()


def test_path_specs_are_stored_relative_to_the_file_and_read_back_whole(tmp_path, monkeypatch):
    assert is_path_spec("meshes/can.obj") and is_path_spec("can.obj?scale=0.5") and is_path_spec("/a/folder")
    assert not any(is_path_spec(spec) for spec in ("barrett", "spray_flask", "box:length=0.1,width=0.05,height=0.1",
                                                   "menagerie:shadow_hand/right_hand"))
    (tmp_path / "meshes").mkdir()
    (tmp_path / "runs").mkdir()
    trimesh.creation.box(extents=(0.05, 0.05, 0.05)).export(tmp_path / "meshes" / "cube.obj")
    monkeypatch.chdir(tmp_path)
    hand = load_robot("barrett")
    one = GraspSet(hand="barrett", object="meshes/cube.obj", joint_names=hand.joint_names,
                   position=np.array([[0.0, 0.0, 0.2]]), rotation=np.eye(3)[None], joints=np.zeros((1, hand.nj)),
                   feasible=np.zeros(1, bool), epsilon=np.zeros(1), volume=np.zeros(1), penetration=np.zeros(1),
                   contacts=np.zeros(1, np.int64))
    write_grasps("runs/g.h5", one)
    with h5py.File("runs/g.h5") as handle:
        assert handle.attrs["object"] == "../meshes/cube.obj" and handle.attrs["hand"] == "barrett"
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    back = read_grasps("../runs/g.h5")
    assert back.object == str(tmp_path / "meshes" / "cube.obj")
    assert get_object(back.object).volume == pytest.approx(0.05 ** 3)
    # the dataset moved with its meshes still finds them
    os.rename(tmp_path, moved := tmp_path.with_name(tmp_path.name + "_moved"))
    try:
        assert read_grasps(moved / "runs" / "g.h5").object == str(moved / "meshes" / "cube.obj")
    finally:
        os.rename(moved, tmp_path)


def test_a_robot_grasp_file_names_its_hand_relative_to_itself(tmp_path):
    from _mnn_data import synthetic_robot_grasps

    from synergrasp.io.robot_grasps import read_robot_grasps, write_robot_grasps

    grasps = synthetic_robot_grasps()
    hand = tmp_path / "robots" / "hand.xml"
    grasps.attrs["hand"] = str(hand)
    (tmp_path / "runs").mkdir()
    write_robot_grasps(tmp_path / "runs" / "g.h5", grasps)
    with h5py.File(tmp_path / "runs" / "g.h5") as handle:
        assert handle.attrs["hand"] == "../robots/hand.xml"
    assert read_robot_grasps(tmp_path / "runs" / "g.h5").attrs["hand"] == str(hand)


def test_stored_and_resolved_specs_are_inverse():
    folder = Path("/data/runs")
    assert stored_spec("/data/meshes/can.obj?scale=0.5", folder) == "../meshes/can.obj?scale=0.5"
    assert resolved_spec("../meshes/can.obj?scale=0.5", folder) == "/data/meshes/can.obj?scale=0.5"
    assert stored_spec("barrett", folder) == resolved_spec("barrett", folder) == "barrett"
    assert resolved_spec("/abs/x.obj", folder) == "/abs/x.obj"
    assert os.path.isabs(resolved_spec("x.obj", folder))
