"""DexGraspBench's grasp records and object folders: records written and read back to 1e-9, the root pose through
the hand's MJCF rest pose, object folders with their own convex pieces and a scale, and ``synergrasp import``."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from synergrasp.cli import main
from synergrasp.errors import FileFormatError, InvalidParameterError, MeshError
from synergrasp.grasp.record import GraspSet
from synergrasp.io import read_grasps
from synergrasp.io.dexgraspbench import mjcf_joint_names, read_records, write_records
from synergrasp.objects import get_object
from synergrasp.robots import load_robot
from synergrasp.spatial import axis_angle_matrix, quat_to_matrix

BOX = (0.05, 0.04, 0.12)


def _object_folder(root, name="assets/box_object"):
    """A DexGraspBench object folder: a box surface and the same box as its one convex piece (unit size x BOX)."""
    folder = root / name
    (folder / "mesh").mkdir(parents=True)
    (folder / "urdf" / "meshes").mkdir(parents=True)
    box = trimesh.creation.box(extents=BOX)
    box.export(folder / "mesh" / "simplified.obj")
    box.export(folder / "urdf" / "meshes" / "convex_piece_000.obj")
    return folder


def _grasps(hand, count=3, seed=0):
    rng = np.random.default_rng(seed)

    def rotation():
        axis = rng.normal(size=3)
        return axis_angle_matrix(axis / np.linalg.norm(axis), rng.uniform(-3.0, 3.0))

    def poses():
        return rng.uniform(-0.1, 0.1, (count, 3)), np.stack([rotation() for _ in range(count)])

    joints = lambda: rng.uniform(hand.joint_lower, hand.joint_upper, (count, hand.nj))  # noqa: E731
    (p, R), (pp, pR), (sp, sR) = poses(), poses(), poses()
    return GraspSet(hand="barrett", object="box", joint_names=hand.joint_names, position=p, rotation=R,
                    joints=joints(), feasible=np.ones(count, bool), epsilon=np.zeros(count), volume=np.zeros(count),
                    penetration=np.zeros(count), contacts=np.zeros(count, np.int64), pregrasp_position=pp,
                    pregrasp_rotation=pR, pregrasp_joints=joints(), squeeze_position=sp, squeeze_rotation=sR,
                    squeeze_joints=joints())


def test_records_round_trip_to_1e9(tmp_path):
    hand = load_robot("barrett")
    grasps = _grasps(hand)
    folder = _object_folder(tmp_path)
    paths = write_records(tmp_path / "graspdata", grasps, hand, "assets/box_object", 0.5)
    back = read_records(paths, hand, "barrett", tmp_path)
    for name in ("position", "rotation", "joints", "pregrasp_position", "pregrasp_rotation", "pregrasp_joints",
                 "squeeze_position", "squeeze_rotation", "squeeze_joints"):
        np.testing.assert_allclose(getattr(back, name), getattr(grasps, name), atol=1e-9, err_msg=name)
    assert back.object == f"{folder.resolve()}?scale=0.5"


def test_a_record_is_the_pose_of_the_hands_mjcf_world_and_every_mjcf_joint(tmp_path):
    """qpos[:7] puts the MJCF's world frame so that its root body, at its rest pose in the MJCF, lands on the grasp."""
    hand = load_robot("barrett")
    grasps = _grasps(hand, count=1)
    path = write_records(tmp_path, grasps, hand, "x", 1.0)[0]
    qpos = np.load(path, allow_pickle=True).item()["grasp_qpos"]
    assert len(qpos) == 7 + len(mjcf_joint_names(hand))
    world_root_p = qpos[:3] + quat_to_matrix(qpos[3:7]) @ hand.mount.root_position
    np.testing.assert_allclose(world_root_p, grasps.position[0], atol=1e-12)
    names = mjcf_joint_names(hand)
    np.testing.assert_allclose(qpos[7 + np.array([names.index(n) for n in hand.joint_names])], grasps.joints[0])


def test_records_of_two_objects_are_refused_and_a_broken_record_named(tmp_path):
    hand = load_robot("barrett")
    grasps = _grasps(hand, count=1)
    _object_folder(tmp_path)
    first = write_records(tmp_path / "a", grasps, hand, "assets/box_object", 0.5)
    second = write_records(tmp_path / "b", grasps, hand, "assets/box_object", 0.7)
    with pytest.raises(InvalidParameterError, match="one object"):
        read_records(first + second, hand, "barrett", tmp_path)
    bad = tmp_path / "bad.npy"
    np.save(bad, {"grasp_qpos": np.zeros(3)}, allow_pickle=True)
    with pytest.raises(FileFormatError, match="bad.npy.*missing"):
        read_records([bad], hand, "barrett", tmp_path)


def test_an_object_folder_collides_with_its_own_pieces_at_its_scale(tmp_path):
    folder = _object_folder(tmp_path)
    obj = get_object(f"{folder}?scale=2")
    np.testing.assert_allclose(obj.aabb.upper - obj.aabb.lower, 2 * np.array(BOX), atol=1e-12)
    geoms = obj.mujoco_geoms()
    assert len(geoms) == 1 and geoms[0].type == "mesh"
    np.testing.assert_allclose(np.ptp(geoms[0].vertices, axis=0), 2 * np.array(BOX), atol=1e-12)
    assert obj.signed_distance(np.zeros((1, 3)))[0] == pytest.approx(-BOX[1], abs=1e-9)  # half the 0.04 x 2
    with pytest.raises(InvalidParameterError, match="scale"):
        get_object(f"{folder}?scale=big")
    (folder / "mesh" / "simplified.obj").unlink()
    with pytest.raises(MeshError, match="simplified.obj"):
        get_object(str(folder))


def test_import_then_validate_at_the_stored_postures(tmp_path, capsys):
    hand = load_robot("barrett")
    grasps = _grasps(hand, count=2)
    _object_folder(tmp_path)
    write_records(tmp_path / "output" / "graspdata" / "box", grasps, hand, "assets/box_object", 1.0)
    out = tmp_path / "imported.h5"
    assert main(["import", str(tmp_path / "output" / "graspdata"), "--hand", "barrett", "--out", str(out),
                 "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    imported = read_grasps(out)
    assert summary["grasps"] == 2 and imported.hand == "barrett"
    np.testing.assert_allclose(imported.squeeze_joints, grasps.squeeze_joints, atol=1e-9)
    assert main(["validate", str(out), "--protocol", "dexgraspbench", "--workers", "1", "--quiet"]) == 0
    capsys.readouterr()
    assert read_grasps(out).attrs["sim_postures"] == "stored"
    assert main(["import", str(tmp_path / "nothing"), "--hand", "barrett", "--out", str(out)]) == 2


def test_export_then_import_gives_the_same_grasps_and_derived_postures(tmp_path, capsys):
    """A file without postures exports with the ones the benchmark protocol derives; the object folder holds the
    object's surface and its MuJoCo geoms as convex pieces; importing the records gives the grasps back to 1e-9."""
    from synergrasp.io import write_grasps
    from synergrasp.sim.dexgraspbench import with_postures

    hand = load_robot("barrett")
    grasps = _grasps(hand, count=2)
    plain = GraspSet(hand="barrett", object="cylinder:diameter=0.05,height=0.2", joint_names=hand.joint_names,
                     position=grasps.position, rotation=grasps.rotation, joints=grasps.joints,
                     feasible=grasps.feasible, epsilon=grasps.epsilon, volume=grasps.volume,
                     penetration=grasps.penetration, contacts=grasps.contacts)
    source = tmp_path / "g.h5"
    write_grasps(source, plain)
    assert main(["export", str(source), "--out", str(tmp_path / "bench"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["records"] == 2 and summary["postures"] == "derived"
    config = (tmp_path / "bench" / "hand.yaml").read_text()
    assert f"xml_path: {hand.mjcf_path}" in config and "tip_body_name: ['f1_distal', 'f2_distal', 'f3_distal']" in config
    exported = get_object(summary["object"])
    np.testing.assert_allclose(exported.aabb.upper, [0.025, 0.025, 0.1], atol=1e-3)
    back = tmp_path / "back.h5"
    assert main(["import", str(tmp_path / "bench" / "graspdata"), "--hand", "barrett", "--no-check", "--out",
                 str(back)]) == 0
    imported, derived = read_grasps(back), with_postures(plain, hand)[0]
    for name in ("position", "rotation", "joints", "pregrasp_joints", "squeeze_joints", "pregrasp_position"):
        np.testing.assert_allclose(getattr(imported, name), getattr(derived, name), atol=1e-9, err_msg=name)
