"""Meshes: loading errors, repair, exact signed distance against trimesh, export round trips, convex decomposition."""

import pickle
import subprocess
import sys

import h5py
import numpy as np
import pytest
import trimesh

from synergrasp.errors import InvalidParameterError, MeshError
from synergrasp.objects import Box, Cylinder, Mesh, Union, convex_decomposition, spray_flask
from synergrasp.objects.mesh_distance import closest_points_on_triangles


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SYNERGRASP_CACHE_DIR", str(tmp_path / "cache"))


def _torus():
    return trimesh.creation.torus(major_radius=0.05, minor_radius=0.015, major_sections=32, minor_sections=16)


def _l_shape():
    return Union([Box((0.05, 0.015, 0.015), position=(0.035, 0, 0)), Box((0.015, 0.05, 0.015), position=(0, 0.035, 0))])


def test_mesh_sdf_matches_trimesh_and_brute_force():
    torus = _torus()
    mesh = Mesh.from_trimesh(torus)
    rng = np.random.default_rng(0)
    points = np.concatenate([rng.uniform(-0.08, 0.08, (300, 3)), rng.uniform(-0.3, 0.3, (100, 3))])
    distance, gradient = mesh.signed_distance_and_gradient(points)
    reference = -trimesh.proximity.signed_distance(torus, points)  # trimesh: positive inside
    np.testing.assert_allclose(distance, reference, atol=1e-5)  # trimesh's own closest points are ~3e-6 off
    triangles = torus.vertices[torus.faces]
    brute = np.array([
        np.linalg.norm(p - closest_points_on_triangles(np.repeat(p[None], len(triangles), 0), triangles)[0], axis=1).min()
        for p in points[:100]
    ])
    np.testing.assert_allclose(np.abs(distance[:100]), brute, atol=1e-12)
    np.testing.assert_array_equal(distance < 0, torus.contains(points))
    np.testing.assert_allclose(np.linalg.norm(gradient, axis=1), 1.0, atol=1e-9)


def test_mesh_gradient_matches_finite_differences():
    mesh = Mesh.from_trimesh(_torus())
    points = np.random.default_rng(1).uniform(-0.08, 0.08, (200, 3))
    _, gradient = mesh.signed_distance_and_gradient(points)
    step = 1e-7
    numeric = np.stack(
        [(mesh.signed_distance(points + step * e) - mesh.signed_distance(points - step * e)) / (2 * step) for e in np.eye(3)],
        axis=1,
    )
    smooth = np.linalg.norm(numeric, axis=1) > 1 - 1e-5
    assert smooth.mean() > 0.9
    np.testing.assert_allclose(numeric[smooth], gradient[smooth], atol=1e-5)


def test_a_mesh_whose_distance_field_is_built_pickles_and_measures_the_same():
    mesh = Mesh.from_trimesh(_torus())
    points = np.random.default_rng(2).uniform(-0.08, 0.08, (100, 3))
    before = mesh.signed_distance(points)  # builds the field and its libigl tree
    copy = pickle.loads(pickle.dumps(mesh))
    np.testing.assert_array_equal(copy.signed_distance(points), before)


def test_generate_on_a_mesh_file_over_worker_processes_exits_cleanly_and_equals_one_process(tmp_path):
    """Two chunks over two workers: the mesh (with its distance field) goes to the workers, and their exit says
    nothing on stderr (libigl's trees freed before the interpreter's teardown)."""
    box = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.06, 0.06, 0.12)).export(box)
    files = {}
    for workers in (2, 1):
        out = tmp_path / f"grasps_{workers}.h5"
        result = subprocess.run([sys.executable, "-m", "synergrasp", "generate", "--hand", "barrett", "--object",
                                 str(box), "--positions", "1", "--orientations", "161", "--workers", str(workers),
                                 "--quiet", "--out", str(out)], capture_output=True, text=True)
        assert result.returncode == 0 and result.stderr == "", result.stderr[-2000:]
        with h5py.File(out) as f:
            files[workers] = {key: f[key][()] for key in ("position", "joints", "feasible")}
    assert len(files[2]["feasible"]) == 161
    for key in files[1]:
        np.testing.assert_array_equal(files[2][key], files[1][key], err_msg=key)


@pytest.mark.parametrize("suffix", ["obj", "stl", "ply"])
def test_export_round_trip_preserves_sdf(tmp_path, suffix):
    flask = spray_flask()
    path = flask.export(tmp_path / f"flask.{suffix}")
    loaded = Mesh.from_file(path)
    points = np.random.default_rng(2).uniform(-1.0, 1.0, (500, 3)) * (flask.aabb.extents / 2 + 0.01)
    exported, union = loaded.signed_distance(points), flask.signed_distance(points)
    outside = union > 0  # the union's SDF is exact outside; inside it underestimates the depth where parts overlap
    assert outside.sum() > 100 and (~outside).sum() > 20
    np.testing.assert_allclose(exported[outside], union[outside], atol=1e-4)
    assert np.all(exported[~outside] <= union[~outside] + 1e-4)
    clear = np.abs(union) > 1e-4
    np.testing.assert_array_equal(exported[clear] < 0, union[clear] < 0)
    np.testing.assert_allclose(loaded.volume, flask.volume, rtol=1e-6)
    assert not list(tmp_path.glob("*.tmp"))


def test_export_rejects_unknown_format(tmp_path):
    with pytest.raises(InvalidParameterError, match="suffix"):
        Box((0.1, 0.1, 0.1)).export(tmp_path / "box.xyz")


def test_mesh_properties_and_sampling():
    cylinder = Cylinder(0.02, 0.1, position=(0.01, 0.0, 0.02))
    mesh = Mesh.from_trimesh(cylinder.to_trimesh())
    np.testing.assert_allclose(mesh.volume, cylinder.volume, rtol=1e-3)
    np.testing.assert_allclose(mesh.center_of_mass, cylinder.center_of_mass, atol=1e-9)
    np.testing.assert_allclose(mesh.bounding_radius, cylinder.bounding_radius, rtol=1e-6)
    points, normals = mesh.sample_surface(300, seed=3)
    np.testing.assert_allclose(mesh.signed_distance(points), 0.0, atol=1e-12)
    np.testing.assert_allclose(cylinder.signed_distance(points + 1e-3 * normals), 1e-3, atol=1e-4)
    assert mesh.is_convex


def test_from_file_recenter_and_scale(tmp_path):
    box = Box((1.0, 2.0, 3.0), position=(10.0, 0.0, 0.0))
    path = box.export(tmp_path / "box_mm.stl")
    mesh = Mesh.from_file(path, scale=0.01, recenter="bbox")
    np.testing.assert_allclose(mesh.aabb.center, 0.0, atol=1e-12)
    np.testing.assert_allclose(mesh.aabb.extents, [0.02, 0.04, 0.06], atol=1e-12)


def test_repairs_duplicate_vertices_and_inverted_winding(tmp_path):
    box = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    soup = trimesh.Trimesh(box.vertices[box.faces].reshape(-1, 3), np.arange(36).reshape(-1, 3)[:, ::-1], process=False)
    mesh = Mesh.from_trimesh(soup)
    assert mesh.volume == pytest.approx(0.006)
    assert mesh.signed_distance([0.0, 0.0, 0.0]) == pytest.approx(-0.05)


def test_mesh_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "missing.obj"
    with pytest.raises(MeshError, match=f"mesh file {missing} does not exist"):
        Mesh.from_file(missing)
    garbage = tmp_path / "garbage.obj"
    garbage.write_text("v 1 2\nf 9 9 9\nnot a mesh\n")
    with pytest.raises(MeshError, match="garbage.obj") as error:
        Mesh.from_file(garbage)
    assert "\n" not in str(error.value)
    empty = tmp_path / "empty.ply"
    empty.write_bytes(b"")
    with pytest.raises(MeshError, match="empty.ply"):
        Mesh.from_file(empty)
    blank = tmp_path / "blank.stl"
    blank.write_text("hello")
    with pytest.raises(MeshError, match="blank.stl holds no triangles"):
        Mesh.from_file(blank)
    with pytest.raises(MeshError, match="unsupported format"):
        Mesh.from_file(tmp_path / "mesh.step")


def test_a_mesh_too_open_to_tell_its_inside_is_rejected(tmp_path):
    sheet = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    sheet.update_faces(np.arange(6))  # three sides of a box: a large open hole
    path = tmp_path / "open.stl"
    sheet.export(path)
    with pytest.raises(MeshError, match="open.stl is too open to tell its inside"):
        Mesh.from_file(path)


def test_non_convex_mesh_is_decomposed_and_the_concavity_is_outside_every_piece():
    l_mesh = Mesh.from_trimesh(_l_shape().to_trimesh())
    assert not l_mesh.is_convex
    pieces = l_mesh.convex_pieces()
    assert len(pieces) > 1
    concavity = np.array([[0.04, 0.04, 0.0]])  # inside the L's hull, outside the L
    assert l_mesh.signed_distance(concavity)[0] > 0.01
    for vertices, faces in pieces:
        piece = trimesh.Trimesh(vertices, faces)
        assert piece.is_watertight and not piece.contains(concavity)[0]
    assert sum(trimesh.Trimesh(v, f).volume for v, f in pieces) == pytest.approx(l_mesh.volume, rel=0.1)
    geoms = l_mesh.mujoco_geoms()
    assert len(geoms) == len(pieces) and all(g.type == "mesh" for g in geoms)


def test_decomposition_is_cached_on_disk(tmp_path):
    torus = _torus()
    first = convex_decomposition(torus.vertices, torus.faces)
    assert len(first) > 1
    assert list((tmp_path / "cache" / "coacd").glob("*.npz"))
    from synergrasp.objects import decomposition

    decomposition._memo.clear()
    again = convex_decomposition(torus.vertices, torus.faces)
    assert len(again) == len(first)
    for (v1, f1), (v2, f2) in zip(first, again):
        np.testing.assert_array_equal(v1, v2)
        np.testing.assert_array_equal(f1, f2)
