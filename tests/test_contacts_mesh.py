"""Mesh collision geoms (synergrasp.grasp.mesh_geom): samples that cover the surface within the covering radius at a
count bounded by area / spacing^2, the projection onto the solid, the refusal of a mesh too large, and the exact
checks of a hand whose fingertips are meshes against the same hand with the same shapes as primitives.

The meshes are built here (a box, an icosphere), so every test runs on a clean clone."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from synergrasp.errors import ModelError
from synergrasp.grasp import contacts, mesh_geom
from synergrasp.grasp.contacts import Tolerances, _covering_radius, evaluate_grasps, hand_collision_geoms
from synergrasp.grasp.mesh_geom import MeshGeometry, check_mesh_size, dense_points
from synergrasp.objects.primitives import Sphere
from synergrasp.robots.model import compile_model

HALF = np.array([0.011, 0.007, 0.018])  # [m] half-sizes of the fingertip box
TIP_RADIUS = 0.009  # [m] radius of the fingertip sphere


def _box_mesh() -> trimesh.Trimesh:
    return trimesh.creation.box(extents=2 * HALF)  # 12 triangles, up to 4 cm edges


def _ball_mesh() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=TIP_RADIUS)  # 5120 triangles


def _surface_points(mesh: trimesh.Trimesh, n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) uniform random points on the triangles, plus every corner and edge midpoint of the triangles."""
    rng = np.random.default_rng(seed)
    triangles = mesh.triangles
    area = mesh.area_faces
    index = rng.choice(len(triangles), size=n, p=area / area.sum())
    u, v = rng.random((2, n))
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    t = triangles[index]
    random = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    corners = triangles.reshape(-1, 3)
    edges = 0.5 * (triangles + triangles[:, [1, 2, 0]]).reshape(-1, 3)
    return np.concatenate([random, corners, edges])


def _geometry(mesh: trimesh.Trimesh) -> MeshGeometry:
    return MeshGeometry(vertices=np.asarray(mesh.vertices, dtype=float), faces=np.asarray(mesh.faces, dtype=np.int64))


@pytest.mark.parametrize("spacing", [0.016, 0.004, 0.002])
@pytest.mark.parametrize("make", [_box_mesh, _ball_mesh], ids=["box", "icosphere"])
def test_mesh_samples_cover_the_surface_within_the_covering_radius(make, spacing):
    mesh = make()
    covering = _covering_radius(spacing)
    samples = _geometry(mesh).surface_samples(covering)
    gap, _ = cKDTree(samples).query(_surface_points(mesh, 100_000))
    assert gap.max() <= covering
    # on the surface, and pairwise farther apart than the thinning radius
    assert np.abs(trimesh.proximity.signed_distance(mesh, samples)).max() < 1e-9
    pair, _ = cKDTree(samples).query(samples, k=2)
    assert pair[:, 1].min() > (1.0 - mesh_geom.DENSE_SHARE) * covering


@pytest.mark.parametrize("make", [_box_mesh, _ball_mesh], ids=["box", "icosphere"])
def test_mesh_sample_count_scales_with_area_over_spacing_squared(make):
    mesh = make()
    counts = []
    for spacing in (0.008, 0.004, 0.002):  # the icosphere's edges are 0.6 mm: finer, every vertex is kept
        count = len(_geometry(mesh).surface_samples(_covering_radius(spacing)))
        counts.append(count)
        assert count <= 3.0 * mesh.area / spacing**2 + 8
    # the icosphere's 2562 vertices are not all kept at any spacing: the count follows the area, not the vertices
    assert counts[1] < len(mesh.vertices) / 5 or make is _box_mesh
    # halving the spacing multiplies the count by about 4
    assert 3.0 < counts[2] / counts[1] < 5.0


def test_mesh_samples_are_deterministic():
    a = _geometry(_ball_mesh()).surface_samples(0.0016)
    b = _geometry(_ball_mesh()).surface_samples(0.0016)
    np.testing.assert_array_equal(a, b)


def test_dense_points_cover_random_triangles_within_max_edge_over_sqrt3():
    rng = np.random.default_rng(5)
    vertices = rng.normal(scale=0.02, size=(60, 3))
    faces = rng.integers(0, 60, size=(20, 3))
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    max_edge = 0.003
    gap, _ = cKDTree(dense_points(vertices, faces, max_edge)).query(_surface_points(mesh, 50_000))
    assert gap.max() <= max_edge / np.sqrt(3.0)


def test_mesh_projection_onto_a_box_equals_the_primitive():
    rng = np.random.default_rng(1)
    points = rng.uniform(-2.5, 2.5, size=(2000, 3)) * HALF
    projected = _geometry(_box_mesh()).project(points)
    np.testing.assert_allclose(projected, np.clip(points, -HALF, HALF), atol=1e-12)


def test_mesh_projection_with_holes_lands_on_the_surface():
    box = _box_mesh()
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)  # one face removed: no solid
    geometry = _geometry(open_box)
    assert not geometry.watertight and _geometry(box).watertight
    inside = np.array([[0.0, 0.0, 0.0], [0.5, -0.2, 0.3]]) * HALF
    projected = geometry.project(inside)
    assert np.abs(trimesh.proximity.closest_point(open_box, projected)[1]).max() < 1e-12
    assert np.linalg.norm(projected - inside, axis=1).min() > 1e-3


# ------------------------------------------------------------------------------------------- hands with meshes
def _mesh_asset(name: str, mesh: trimesh.Trimesh) -> str:
    vertex = " ".join(f"{x:.17g}" for x in np.asarray(mesh.vertices).ravel())
    face = " ".join(str(i) for i in np.asarray(mesh.faces).ravel())
    return f'<mesh name="{name}" vertex="{vertex}" face="{face}"/>'


def _hand(meshes: bool) -> object:
    """Three fingers at 120 degrees around z, on hinges, each with a box link and a sphere tip (primitives or the
    same shapes as meshes); the inner side of the box faces the z axis at 30 mm."""
    fingers = []
    for i in range(3):
        angle = 2 * np.pi * i / 3
        c, s = np.cos(angle), np.sin(angle)
        r = 0.03 + HALF[0]
        link = 'type="mesh" mesh="link"' if meshes else f'type="box" size="{HALF[0]} {HALF[1]} {HALF[2]}"'
        tip = 'type="mesh" mesh="tip"' if meshes else f'type="sphere" size="{TIP_RADIUS}"'
        fingers.append(f"""
      <body name="f{i}" pos="{r * c:.12f} {r * s:.12f} 0" xyaxes="{c:.12f} {s:.12f} 0 {-s:.12f} {c:.12f} 0">
        <joint name="j{i}" axis="0 1 0" pos="0 0 -0.03" range="-0.6 0.6"/>
        <geom name="f{i}_link" {link}/>
        <geom name="f{i}_tip" {tip} pos="0 0 0.03"/>
        <site name="f{i}_site" pos="{-HALF[0]} 0 0"/>
      </body>""")
    xml = f"""
<mujoco model="meshhand">
  <compiler angle="radian"/>
  <asset>{_mesh_asset("link", _box_mesh())}{_mesh_asset("tip", _ball_mesh())}</asset>
  <worldbody>
    <body name="base">
      <geom name="palm" type="box" pos="0 0 -0.06" size="0.045 0.045 0.005"/>
      <site name="palm" pos="0 0 -0.055"/>{''.join(fingers)}
    </body>
  </worldbody>
</mujoco>"""
    sites = [f"f{i}_site" for i in range(3)]
    return compile_model(mujoco.MjModel.from_xml_string(xml), name="meshhand" if meshes else "primhand",
                         sidecar={"palm_site": "palm", "approach_axis": [0, 0, 1], "fingertip_sites": sites,
                                  "contact_sites": sites})


PRIMITIVE_HAND, MESH_HAND = _hand(meshes=False), _hand(meshes=True)


def test_the_mesh_hand_has_mesh_geoms_where_the_other_has_primitives():
    kinds = [g.kind for g in hand_collision_geoms(MESH_HAND)]
    assert kinds.count(int(mujoco.mjtGeom.mjGEOM_MESH)) == 6
    assert int(mujoco.mjtGeom.mjGEOM_MESH) not in [g.kind for g in hand_collision_geoms(PRIMITIVE_HAND)]
    # one MeshGeometry per MuJoCo mesh: the three links share their samples
    links = [g.mesh for g in hand_collision_geoms(MESH_HAND) if g.name.endswith("_link")]
    assert links[0] is links[1] is links[2]


def _poses(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    position = rng.normal(scale=0.004, size=(n, 3))
    angle = rng.normal(scale=0.15, size=n)
    rotation = np.array([[[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]] for a in angle])
    joints = rng.uniform(-0.15, 0.15, size=(n, 3))
    return position, rotation, joints


def test_evaluate_grasps_on_mesh_geoms_agrees_with_the_primitives():
    """The same shapes as meshes and as primitives: the geom distances near the object agree within the covering
    tolerance (closer in fact: the box mesh is exact, the icosphere is within 0.03 mm of its sphere), and so do the
    contacts and the penetration."""
    ball = Sphere(radius=0.03)
    position, rotation, joints = _poses(60, seed=2)
    tolerances = Tolerances()
    primitive = evaluate_grasps(PRIMITIVE_HAND, ball, position, rotation, joints, tolerances)
    mesh = evaluate_grasps(MESH_HAND, ball, position, rotation, joints, tolerances)
    near = contacts._covering_radius(tolerances.coarse_spacing) + tolerances.contact_distance
    close = (primitive.geom_distance < near) & (mesh.geom_distance < near)
    assert close.sum() > 60  # the links touch or penetrate in most poses
    gap = np.abs(mesh.geom_distance - primitive.geom_distance)[close]
    assert gap.max() <= _covering_radius(tolerances.sample_spacing)
    assert gap.max() < 2e-4
    np.testing.assert_allclose(mesh.penetration, primitive.penetration, atol=2e-4)
    assert (primitive.penetration > 1e-3).any() and (primitive.penetration == 0).any()
    assert np.mean(mesh.contacts == primitive.contacts) > 0.9


def test_a_mesh_penetration_between_the_samples_is_found():
    """A box face pushed 0.7 mm into a large ball: the deepest point is the face centre, far from any sample at a
    1 cm spacing; the ascent on the mesh finds it as on the primitive."""
    tolerances = Tolerances(sample_spacing=0.01)
    centre = np.array([0.03 + 2 * HALF[0] + 0.5 - 0.0007, 0.0, 0.0])
    ball = Sphere(radius=0.5, position=centre)
    for hand in (PRIMITIVE_HAND, MESH_HAND):
        result = evaluate_grasps(hand, ball, np.zeros(3), np.eye(3), np.zeros(3), tolerances)
        assert result.penetration[0] == pytest.approx(0.0007, abs=5e-5)


def test_fine_to_coarse_search_of_a_mesh_geom_equals_all_pairs():
    geoms = hand_collision_geoms(MESH_HAND)
    g = [geom.name for geom in geoms].index("f0_tip")
    fine, nearest, distance = contacts._fine_samples(MESH_HAND, g, 0.016, 0.002)
    coarse = contacts.hand_surface_points(MESH_HAND, 0.016)
    gap = np.linalg.norm(fine[:, None] - coarse.local[None], axis=2)
    gap[:, coarse.geom != g] = np.inf
    np.testing.assert_allclose(distance, gap.min(axis=1), atol=1e-15)
    np.testing.assert_allclose(gap[np.arange(len(fine)), nearest], distance, atol=1e-15)


# ----------------------------------------------------------------------------------------------- the limit
def test_a_mesh_too_large_is_refused_with_one_line_naming_it():
    check_mesh_size("tip", 150_000, 300_000)  # a real hand mesh passes
    with pytest.raises(ModelError) as error:
        check_mesh_size("tip", 1_500_000, 3_000_000)
    message = str(error.value)
    assert "\n" not in message
    assert "'tip'" in message and "1500000 vertices" in message and "3000000 faces" in message
    assert str(mesh_geom.MAX_MESH_FACES) in message


def test_a_hand_with_a_mesh_above_the_limit_is_refused_up_front(monkeypatch):
    monkeypatch.setattr(mesh_geom, "MAX_MESH_FACES", 5000)  # the icosphere tips have 5120 faces
    hand = _hand(meshes=True)
    with pytest.raises(ModelError, match=r"mesh geom 'f0_tip' has 2562 vertices and 5120 faces.*5000 faces"):
        evaluate_grasps(hand, Sphere(radius=0.03), np.zeros(3), np.eye(3), np.zeros(3))


SHADOW = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands" / "shadow_hand" / "assets"


def test_shadow_fingertip_mesh_samples_cover_it():
    """A real hand mesh (the Shadow Hand's distal phalanx, 5374 faces) from ../shared, when it is there."""
    path = SHADOW / "f_distal_pst.obj"
    if not path.is_file():
        pytest.skip("the shared ecosystem hands are not on this machine")
    mesh = trimesh.load(path, force="mesh", process=False)
    mesh.apply_scale(0.001)
    spacing = 0.002
    samples = _geometry(mesh).surface_samples(_covering_radius(spacing))
    assert len(samples) < 3.0 * mesh.area / spacing**2 < len(mesh.vertices) + len(mesh.faces)
    gap, _ = cKDTree(samples).query(_surface_points(mesh, 100_000))
    assert gap.max() <= _covering_radius(spacing)
