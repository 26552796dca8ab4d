"""``synergrasp validate`` and the grid render: the success column round-trips, JSON agrees with the column."""

from __future__ import annotations

import synergrasp  # noqa: F401, I001 (first: it sets MUJOCO_GL=egl before MuJoCo loads, for offscreen renders)
import json

import mujoco
import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.grasp.record import GraspSet
from synergrasp.io import read_grasps, write_grasps
from synergrasp.objects import get_object
from synergrasp.robots import load_robot
from synergrasp.sim.options import ExecutionOptions
from synergrasp.sim.render import (BORDER, FAILURE_RGB, FRAME_AXIS_LENGTH, SUCCESS_RGB, GraspRenderer, draw_frames,
                                   frame_camera, render_grasp_grid, tile_images)
from synergrasp.sim.scene import build_scene

from model_checks import BARRETT_WRAP_ROTATION, USER_HAND, wrap_barrett

OBJECT = "cylinder:diameter=0.06,height=0.2"
R_OBJECT_ROOT = BARRETT_WRAP_ROTATION


@pytest.fixture(scope="module")
def grasp_file_rows():
    """A wrapping grasp, the same pose 0.3 m out of reach, and the wrapping grasp again; expected [T, F, T]."""
    hand, obj = load_robot("barrett"), get_object(OBJECT)
    position, joints = wrap_barrett(hand, obj, 0.03)
    positions = np.stack([position, position - 0.3 * R_OBJECT_ROOT[:, 2], position])
    count = len(positions)
    return GraspSet(
        hand="barrett", object=OBJECT, joint_names=hand.joint_names, position=positions,
        rotation=np.stack([R_OBJECT_ROOT] * count), joints=np.stack([joints] * count),
        feasible=np.ones(count, bool), epsilon=np.zeros(count), volume=np.zeros(count),
        penetration=np.zeros(count), contacts=np.zeros(count, np.int64), attrs={"note": "test"},
    )


def test_validate_json_into_a_copy_leaves_the_input_unchanged(tmp_path, capsys, grasp_file_rows):
    source, copy = tmp_path / "g.h5", tmp_path / "validated.h5"
    write_grasps(source, grasp_file_rows)
    code = main(["validate", str(source), "--json", "--out", str(copy)])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0
    validated = read_grasps(copy)
    assert validated.success.tolist() == [True, False, True]
    assert summary["success_rate"] == pytest.approx(validated.success.mean())
    assert (summary["grasps"], summary["succeeded"], summary["failed"]) == (3, 2, 1)
    assert validated.attrs["note"] == "test" and validated.attrs["sim_friction"] == 0.5
    np.testing.assert_array_equal(validated.joints, grasp_file_rows.joints)  # the grasps themselves are unchanged
    assert read_grasps(source).success is None


def test_an_interrupted_validation_keeps_its_verdicts_and_a_second_run_tests_only_the_rest(tmp_path, capsys,
                                                                                             grasp_file_rows,
                                                                                             ctrl_c_after, monkeypatch):
    """Ctrl-C after the first task of 4 grasps: the file keeps their verdicts (the others untested, marked), exit
    130; run again, only the 5 others are tested, and the file equals an uninterrupted validation's; other settings
    or other code test every row anew."""
    from synergrasp.grasp.record import INTERRUPTED_ATTR, TESTED_COLUMN

    rows = grasp_file_rows.select([0, 1, 2, 0, 1, 2, 0, 1, 2])
    whole, path = tmp_path / "whole.h5", tmp_path / "g.h5"
    write_grasps(whole, rows)
    write_grasps(path, rows)
    assert main(["validate", str(whole), "--workers", "1", "--quiet"]) == 0
    expected = read_grasps(whole)
    ctrl_c_after(4)  # the first task's 4 grasps
    capsys.readouterr()
    assert main(["validate", str(path), "--workers", "1", "--quiet"]) == 130
    assert "interrupted; kept the verdicts of 4 of 9 grasps" in capsys.readouterr().err
    kept = read_grasps(path)
    assert kept.extra[TESTED_COLUMN].tolist() == [True] * 4 + [False] * 5 and kept.attrs[INTERRUPTED_ATTR]
    assert kept.success.tolist() == expected.success[:4].tolist() + [False] * 5
    assert main(["learn", str(path), "--rows", "held", "--out", str(tmp_path / "model.h5")]) == 2
    assert "an interrupted validation (4 of 9 grasps tested)" in capsys.readouterr().err  # not its partial verdicts
    ctrl_c_after(None)
    assert main(["validate", str(path), "--workers", "1", "--quiet"]) == 0
    assert "5 tested now" in capsys.readouterr().out
    resumed = read_grasps(path)
    np.testing.assert_array_equal(resumed.success, expected.success)
    assert TESTED_COLUMN not in resumed.extra and not resumed.attrs[INTERRUPTED_ATTR]
    assert {k: v for k, v in resumed.attrs.items() if k != INTERRUPTED_ATTR} == {
        k: v for k, v in expected.attrs.items() if k != INTERRUPTED_ATTR}
    assert main(["validate", str(path), "--workers", "1", "--quiet", "--friction", "0.4"]) == 0  # other settings
    assert "tested now" not in capsys.readouterr().out  # test every row anew
    ctrl_c_after(4)
    assert main(["validate", str(path), "--workers", "1", "--quiet"]) == 130
    ctrl_c_after(None)
    monkeypatch.setattr("synergrasp.sim.validate.code_version", lambda: "other code")  # after an upgrade
    capsys.readouterr()
    assert main(["validate", str(path), "--workers", "1", "--quiet"]) == 0
    assert "tested now" not in capsys.readouterr().out and read_grasps(path).attrs["sim_code_version"] == "other code"


def test_a_resumed_validation_shares_every_setting_of_the_interrupted_one(grasp_file_rows):
    """The rows left to test are given only to a validation of the same settings: one of the execution's that the
    command line cannot set (the squeeze's 0.3 rad, the closing time) differs, and every row is tested anew."""
    from dataclasses import replace

    from synergrasp.grasp.record import INTERRUPTED_ATTR, TESTED_COLUMN
    from synergrasp.sim.options import ValidationOptions
    from synergrasp.sim.validate import physics_attrs, resumable_rows

    hand, options = load_robot("barrett"), ValidationOptions()
    rows = grasp_file_rows
    interrupted = GraspSet(hand=rows.hand, object=rows.object, joint_names=rows.joint_names, position=rows.position,
                           rotation=rows.rotation, joints=rows.joints, feasible=rows.feasible, epsilon=rows.epsilon,
                           volume=rows.volume, penetration=rows.penetration, contacts=rows.contacts,
                           success=np.array([True, False, False]),
                           attrs={**physics_attrs(hand, options), INTERRUPTED_ATTR: True},
                           extra={TESTED_COLUMN: np.array([True, True, False])})
    assert resumable_rows(interrupted, hand, options).tolist() == [2]
    for execution in (replace(options.execution, closing=0.4), replace(options.execution, close_time=0.8)):
        assert resumable_rows(interrupted, hand, replace(options, execution=execution)) is None
    assert resumable_rows(interrupted, hand, replace(options, stop_at_failure=False)) is None


def test_validate_in_place_writes_the_success_column(tmp_path, capsys, grasp_file_rows):
    path = tmp_path / "g.h5"
    write_grasps(path, grasp_file_rows.select([0, 1]))
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "success_rate 0.500" in out
    assert read_grasps(path).success.tolist() == [True, False]


def test_validate_bad_input_is_one_line_with_exit_code_2(tmp_path, capsys, grasp_file_rows):
    path = tmp_path / "g.h5"
    write_grasps(path, grasp_file_rows.select([0]))
    assert main(["validate", str(path), "--workers", "0"]) == 2
    assert main(["validate", str(tmp_path / "missing.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("synergrasp validate: error:") for line in err)
    assert read_grasps(path).success is None


def test_tile_images_places_each_image_row_by_row():
    images = np.stack([np.full((2, 3, 3), value, np.uint8) for value in (10, 20, 30)])
    grid = tile_images(images, columns=2)
    assert grid.shape == (4, 6, 3)
    assert (grid[:2, :3] == 10).all() and (grid[:2, 3:] == 20).all() and (grid[2:, :3] == 30).all()
    assert (grid[2:, 3:] == 255).all()


def test_grasp_grid_has_one_cell_per_grasp_with_the_outcome_border(grasp_file_rows):
    hand, obj = load_robot("barrett"), get_object(OBJECT)
    g = grasp_file_rows
    width, height = 64, 48
    grid = render_grasp_grid(hand, obj, g.position, g.rotation, g.joints, success=np.array([True, False, True]),
                             columns=2, width=width, height=height)
    assert grid.shape == (2 * height, 2 * width, 3)
    np.testing.assert_array_equal(grid[0, width // 2], SUCCESS_RGB)
    np.testing.assert_array_equal(grid[height // 2, width + BORDER // 2], FAILURE_RGB)
    cell = grid[BORDER:height - BORDER, BORDER:width - BORDER].astype(int)
    assert cell.std() > 5  # something was drawn, not a blank background


def test_a_reused_renderer_draws_what_a_scene_compiled_with_the_pose_draws(grasp_file_rows):
    """GraspRenderer moves the root body and the object in one compiled scene; each image is the render of a scene
    compiled with that pose, whatever was drawn before it."""
    hand, obj = load_robot("barrett"), get_object(OBJECT)
    g = grasp_file_rows
    object_position, object_rotation = np.array([0.01, -0.02, 0.03]), R_OBJECT_ROOT.T
    with GraspRenderer(hand, obj, width=64, height=48) as renderer:
        reused = [renderer.render(g.joints[k], g.position[k], g.rotation[k]) for k in (1, 0)]
        moved = renderer.render(g.joints[0], g.position[0], g.rotation[0], object_position, object_rotation)
    for k, image in zip((1, 0), reused):
        scene = build_scene(hand, obj, base_position=g.position[k], base_rotation=g.rotation[k], studio=True)
        data = mujoco.MjData(scene.model)
        scene.set_joints(data, g.joints[k])
        mujoco.mj_forward(scene.model, data)
        with mujoco.Renderer(scene.model, height=48, width=64) as fresh:
            fresh.update_scene(data, camera=frame_camera(scene.model, data))
            # the same picture: a compiled pose also moves the scene's extent, which sizes the shadow maps, so a
            # few edge pixels may differ
            assert np.mean(image != fresh.render()) < 0.002
    assert np.mean(reused[0] != reused[1]) > 0.05 and np.mean(moved != reused[1]) > 0.01  # poses that show


@pytest.mark.parametrize("free", [False, True])
def test_the_renderer_puts_the_hand_root_where_it_is_asked(tmp_path, free):
    """By the body pose for a fixed root, by the free joint for a root on one (a free root's body pose is only its
    joint's start)."""
    path = tmp_path / "hand.xml"
    path.write_text(USER_HAND.replace('<body name="palm_body">', '<body name="palm_body" pos="0.1 0 0">'
                                      + ("<freejoint/>" if free else "")))
    hand = load_robot(path)
    position, rotation = np.array([0.02, -0.03, 0.2]), R_OBJECT_ROOT
    with GraspRenderer(hand, get_object(OBJECT), width=32, height=24) as renderer:
        renderer.render(np.zeros(hand.nj), position, rotation)
        root = mujoco.mj_name2id(renderer.scene.model, mujoco.mjtObj.mjOBJ_BODY, "palm_body")
        np.testing.assert_allclose(renderer.data.xpos[root], position, atol=1e-12)
        np.testing.assert_allclose(renderer.data.xmat[root].reshape(3, 3), rotation, atol=1e-12)
        renderer.render()  # no pose: the MJCF's
        np.testing.assert_allclose(renderer.data.xpos[root], [0.1, 0.0, 0.0], atol=1e-12)


def test_frames_mark_the_palm_site_its_approach_axis_and_the_fingertips():
    hand = load_robot("barrett")
    with GraspRenderer(hand, None, width=160, height=120) as renderer:
        plain = renderer.render()
        framed = renderer.render(frames=True)
        scene, model, data = renderer._renderer.scene, renderer.scene.model, renderer.data
        palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, hand.palm_site)
        before = scene.ngeom
        added = draw_frames(scene, model, data, hand)
        assert added == 4 + len(hand.fingertip_sites) + len(hand.contact_sites) and scene.ngeom == before + added
        approach = scene.geoms[before + 3]  # x, y, z, then the approach arrow: from the palm site along its axis
        np.testing.assert_allclose(approach.pos, data.site_xpos[palm], atol=1e-6)
        axis = data.site_xmat[palm].reshape(3, 3) @ hand.approach_axis
        np.testing.assert_allclose(approach.mat.reshape(3, 3)[:, 2], axis, atol=1e-6)
        np.testing.assert_allclose(approach.size[2], 2 * FRAME_AXIS_LENGTH, rtol=1e-6)
        tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, hand.fingertip_sites[0])
        np.testing.assert_allclose(scene.geoms[before + 4].pos, data.site_xpos[tip], atol=1e-6)
    yellow = lambda image: np.count_nonzero((image[..., 0] > 180) & (image[..., 1] > 150) & (image[..., 2] < 80))  # noqa: E731
    assert yellow(plain) == 0 < yellow(framed)


def test_validate_no_hold_is_recorded_and_the_wrapping_grasp_still_holds(tmp_path, capsys, grasp_file_rows):
    source, copy = tmp_path / "g.h5", tmp_path / "free.h5"
    write_grasps(source, grasp_file_rows.select([0, 1]))
    assert main(["validate", str(source), "--out", str(copy), "--no-hold", "--json"]) == 0
    capsys.readouterr()
    validated = read_grasps(copy)
    assert validated.success.tolist() == [True, False]
    assert not validated.attrs["sim_hold_object"] and validated.attrs["sim_lock"]  # the Barrett's joints lock
    assert main(["validate", str(source), "--json"]) == 0
    assert read_grasps(source).attrs["sim_hold_object"] and not read_grasps(source).attrs["sim_squeeze_held"]
    assert read_grasps(source).attrs["sim_retreat"] == ExecutionOptions().retreat > 0
    assert main(["validate", str(source), "--out", str(copy), "--squeeze-held", "--json"]) == 0
    capsys.readouterr()
    validated = read_grasps(copy)  # the wrapping grasp holds whichever way it is squeezed
    assert validated.attrs["sim_squeeze_held"] and validated.success.tolist() == [True, False]


def test_validate_at_grasp_starts_from_the_grasp_itself(tmp_path, capsys, grasp_file_rows):
    """--at-grasp: no back-off and no opening, recorded in the file; a grasp that holds from the approach holds
    when closed from its own posture too (the wrapping Barrett grasp of the fixture)."""
    source, copy = tmp_path / "g.h5", tmp_path / "at.h5"
    write_grasps(source, grasp_file_rows.select([0]))
    assert main(["validate", str(source), "--out", str(copy), "--at-grasp", "--json"]) == 0
    capsys.readouterr()
    validated = read_grasps(copy)
    assert validated.attrs["sim_retreat"] == 0.0 and validated.attrs["sim_opening"] == 0.0
    assert validated.success.tolist() == [True]


def test_validate_protocol_lift_lifts_the_wrapped_cylinder_off_its_table(tmp_path, capsys, grasp_file_rows):
    """--protocol lift: the cylinder stands free on a table under gravity; the wrap grasp closes on it and lifts it
    10 cm, the same grasp out of reach leaves it standing (fails), and the settings are recorded."""
    source, copy = tmp_path / "g.h5", tmp_path / "lift.h5"
    write_grasps(source, grasp_file_rows.select([0, 1]))
    assert main(["validate", str(source), "--out", str(copy), "--protocol", "lift", "--json"]) == 0
    capsys.readouterr()
    validated = read_grasps(copy)
    assert validated.success.tolist() == [True, False]
    assert validated.attrs["sim_protocol"] == "lift" and validated.attrs["sim_lift_height"] == 0.1
    assert not validated.attrs["sim_hold_object"]  # nothing but the table holds it while the hand closes
