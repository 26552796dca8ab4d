"""Built-in objects, parametric specs, unions and the spray flask."""

import numpy as np
import pytest

from synergrasp.errors import InvalidParameterError, MeshError, NotFoundError
from synergrasp.objects import (
    FAMILIES,
    PAPER1_FAMILIES,
    Box,
    Cylinder,
    Mesh,
    Sphere,
    Superquadric,
    Union,
    get_object,
    list_objects,
    parse_spec,
    spray_flask,
)
from synergrasp.objects import flask as flask_module


def test_list_objects_names_are_all_gettable():
    names = [info.name for info in list_objects()]
    assert {"spray_flask", "sphere", "cylinder", "box"} <= set(names)
    for info in list_objects():
        assert info.description
        assert get_object(info.name).volume > 0


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("sphere:diameter=0.06", Sphere(0.03)),
        ("cylinder:diameter=0.05,height=0.2", Cylinder(0.025, 0.2)),
        ("box:length=0.1,width=0.05,height=0.15", Box((0.05, 0.025, 0.075))),
        ("box: length = 0.1 , width=0.05,height=0.2", Box((0.05, 0.025, 0.1))),  # spaces do not matter
        ("sphere", Sphere(0.03)),
    ],
)
def test_specs_build_the_expected_primitives(spec, expected):
    assert get_object(spec) == expected


@pytest.mark.parametrize(
    ("spec", "error", "message"),
    [
        ("cone:height=0.1", NotFoundError, "unknown object family 'cone'; available: box, cylinder, sphere"),
        ("sphere:radius=0.1", InvalidParameterError, "unknown key 'radius' .* sphere takes: diameter"),
        ("sphere:diameter=abc", InvalidParameterError, "value of 'diameter' .* positive number in metres; got 'abc'"),
        ("sphere:diameter=-0.1", InvalidParameterError, "got '-0.1'"),
        ("sphere:diameter=nan", InvalidParameterError, "got 'nan'"),
        ("sphere:diameter", InvalidParameterError, "value of 'diameter'"),
        ("cylinder:height=0.1,height=0.2", InvalidParameterError, "given twice"),
        ("box: length = 0.1 , height=0.2", InvalidParameterError, "does not give width; give every size"),
        ("teapot", NotFoundError, "unknown object 'teapot'; available: .*spray_flask"),
    ],
)
def test_spec_errors_are_clear(spec, error, message):
    with pytest.raises(error, match=message):
        get_object(spec)


def test_paper1_ranges_are_data_and_defaults_lie_inside():
    assert PAPER1_FAMILIES["sphere"]["diameter"].low == pytest.approx(0.027)
    assert PAPER1_FAMILIES["sphere"]["diameter"].high == pytest.approx(0.096)
    assert (PAPER1_FAMILIES["cylinder"]["height"].low, PAPER1_FAMILIES["cylinder"]["height"].high) == (0.16, 0.25)
    assert (PAPER1_FAMILIES["cylinder"]["diameter"].low, PAPER1_FAMILIES["cylinder"]["diameter"].high) == (0.012, 0.075)
    assert (PAPER1_FAMILIES["box"]["length"].low, PAPER1_FAMILIES["box"]["length"].high) == (0.085, 0.12)
    for name, family in FAMILIES.items():
        assert parse_spec(family.spec()) == get_object(name)
        for key, limits in PAPER1_FAMILIES[name].items():
            assert limits.low <= family.defaults[key] <= limits.high


def test_mesh_paths_are_object_names(tmp_path):
    path = Box((0.01, 0.02, 0.03)).export(tmp_path / "part.stl")
    for name in (str(path), path):
        obj = get_object(name)
        assert isinstance(obj, Mesh) and obj.volume == pytest.approx(48e-6)
    with pytest.raises(MeshError, match="does not exist"):
        get_object(str(tmp_path / "nothing.obj"))


@pytest.mark.parametrize("far", [0.1, 1.0])
def test_union_is_the_minimum_of_its_parts_with_the_argmin_gradient(far):
    """To the bit, although the union skips the parts that cannot be nearest (points ``far`` out make it skip
    most); a superquadric part (no exact distance) is never skipped."""
    parts = [Sphere(0.03), Box((0.02, 0.02, 0.05), position=(0.04, 0, 0)), Cylinder(0.01, 0.1, quat=(0.7, 0.7, 0, 0)),
             Superquadric(0.01, 0.02, 0.015, 0.5, 0.8, position=(-0.05, 0.0, 0.02))]
    union = Union(parts)
    points = np.random.default_rng(0).uniform(-far, far, (500, 3))
    distance, gradient = union.signed_distance_and_gradient(points)
    stacked = np.stack([p.signed_distance(points) for p in parts])
    np.testing.assert_array_equal(distance, stacked.min(axis=0))
    np.testing.assert_array_equal(union.signed_distance(points), distance)
    nearest = union.nearest_part(points)
    for index, part in enumerate(parts):
        chosen = nearest == index
        np.testing.assert_array_equal(gradient[chosen], part.signed_distance_and_gradient(points[chosen])[1])
    assert union.bounding_radius == max(p.bounding_radius for p in parts)


def test_union_volume_and_com_match_monte_carlo():
    union = Union([Sphere(0.03), Box((0.02, 0.02, 0.05), position=(0.03, 0, 0))])
    rng = np.random.default_rng(1)
    lower, upper = union.aabb.lower, union.aabb.upper
    samples = rng.uniform(lower, upper, (400_000, 3))
    inside = union.contains(samples)
    box_volume = np.prod(upper - lower)
    monte_carlo = inside.mean() * box_volume
    standard_error = np.sqrt(inside.mean() * (1 - inside.mean()) / len(samples)) * box_volume
    assert abs(union.volume - monte_carlo) < 4 * standard_error
    np.testing.assert_allclose(union.center_of_mass, samples[inside].mean(axis=0), atol=5e-4)


def test_spray_flask_dimensions_and_frame():
    flask = spray_flask()
    np.testing.assert_allclose(flask.aabb.center, 0.0, atol=1e-12)  # origin at the bounding-box centre
    height = flask.aabb.extents[2]
    assert height == pytest.approx(flask_module.TOTAL_HEIGHT) and 0.24 <= height <= 0.26
    assert flask.aabb.extents[1] == pytest.approx(2 * flask_module.BODY_RADIUS)  # 7 cm across
    assert len(flask.parts) == len(flask_module.FLASK_PART_NAMES)
    assert flask.to_trimesh().is_watertight
    assert flask.to_trimesh().body_count == 1  # all parts connected
    # the nozzle tip is the front-most point; the body bottom is the lowest point
    base = flask_module.FLASK_BOX_CENTER
    tip_z = flask_module.TOTAL_HEIGHT - flask_module.NOZZLE_HEIGHT_BELOW_TOP - base[2]
    assert flask.signed_distance([flask.aabb.upper[0], 0.0, tip_z]) == pytest.approx(0.0, abs=1e-12)
    assert flask.signed_distance([-base[0], 0.0, -height / 2]) == pytest.approx(0.0, abs=1e-12)
    # the body is thicker than the neck: a point 2 cm off the axis is inside at mid-body, outside at the neck
    neck_z = (flask_module._NECK_BOTTOM + flask_module.NECK_HEIGHT / 2) - base[2]
    assert flask.contains([[-base[0] - 0.02, 0, -0.05]])[0] and not flask.contains([[-base[0] - 0.02, 0, neck_z]])[0]
