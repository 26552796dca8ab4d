"""DexGraspBench's grasp records and object folders: records written and read back to 1e-9, the root pose through
the hand's MJCF rest pose, object folders with their own convex pieces and a scale, and ``synergrasp import``."""

from __future__ import annotations

import json
from dataclasses import replace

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
    # a shorter set written to the same folder leaves no record of the longer one behind
    assert len(write_records(tmp_path / "graspdata", grasps.select([0]), hand, "assets/box_object", 0.5)) == 1
    assert sorted(p.name for p in (tmp_path / "graspdata").iterdir()) == ["0.npy"]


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


POSED = ("position", "rotation", "joints", "pregrasp_position", "pregrasp_rotation", "pregrasp_joints",
         "squeeze_position", "squeeze_rotation", "squeeze_joints")


def test_a_benchmark_dataset_goes_in_through_validate_learn_and_synthesize_and_out_again(tmp_path, capsys):
    """The whole exchange on one dataset in the benchmark's layout (records written by ``export`` from Barrett
    grasps of a box, standing in for BODex output): import, validate --protocol dexgraspbench at its stored
    postures, learn from the grasps that held, synthesize, export, import again."""
    from synergrasp.graspable.files import model_from_data
    from synergrasp.graspable.learning import learn_grasp_model
    from synergrasp.io import read_model
    from synergrasp.sim.dexgraspbench import benchmark_grasps, benchmark_postures

    hand = load_robot("barrett")
    call = lambda *argv: main([str(a) for a in argv])  # noqa: E731
    generated = tmp_path / "generated.h5"
    assert call("generate", "--hand", "barrett", "--object", "box:length=0.05,width=0.06,height=0.12",
                "--positions", 1, "--orientations", 12, "--workers", 1, "--quiet", "--out", generated) == 0
    source = read_grasps(generated)
    for name in POSED:  # generate writes the postures the benchmark protocol runs
        np.testing.assert_array_equal(getattr(source, name), getattr(benchmark_postures(hand, source), name))
    assert call("export", generated, "--out", tmp_path / "dataset") == 0

    # in: the records become a grasp file, postures and all, the object its folder
    imported_path = tmp_path / "imported.h5"
    assert call("import", tmp_path / "dataset" / "graspdata", "--hand", "barrett", "--quiet",
                "--out", imported_path) == 0
    imported = read_grasps(imported_path)
    for name in POSED:
        np.testing.assert_allclose(getattr(imported, name), getattr(source, name), atol=1e-9, err_msg=name)
    obj = get_object(imported.object)

    # validate: the file's verdicts are the protocol's on its stored postures
    assert call("validate", imported_path, "--protocol", "dexgraspbench", "--workers", 1, "--quiet") == 0
    validated = read_grasps(imported_path)
    expected = benchmark_grasps(hand, obj, imported, workers=1)
    np.testing.assert_array_equal(validated.success, expected.success)
    np.testing.assert_allclose(validated.extra["sim_translation"], expected.translation)
    assert validated.attrs["sim_postures"] == "stored" and 0 < expected.success.sum()

    # learn from the grasps that held
    model_path = tmp_path / "model.h5"
    assert call("learn", imported_path, "--rows", "held", "--components", 2, "--workers", 1, "--quiet",
                "--out", model_path) == 0
    data = read_model(model_path)
    assert data.attrs["training_grasps"] == int(validated.success.sum())
    in_memory = learn_grasp_model(validated.select(validated.success), n_components=2, workers=1)
    np.testing.assert_allclose(model_from_data(data).space_.means_, in_memory.space_.means_, atol=1e-10)

    # synthesize: new grasps of the imported object, with the postures the benchmark will run
    synth_path = tmp_path / "synth.h5"
    assert call("synthesize", model_path, "--trials", 6, "--quiet", "--out", synth_path) == 0
    synth = read_grasps(synth_path)
    assert len(synth) == 6 and synth.object == imported.object
    for name in POSED:
        np.testing.assert_array_equal(getattr(synth, name), getattr(benchmark_postures(hand, synth), name))

    # out: the synthesized grasps as records, and back to 1e-9
    assert call("export", synth_path, "--out", tmp_path / "out") == 0
    assert call("import", tmp_path / "out" / "graspdata", "--hand", "barrett", "--no-check",
                "--out", tmp_path / "back.h5") == 0
    back = read_grasps(tmp_path / "back.h5")
    for name in POSED:
        np.testing.assert_allclose(getattr(back, name), getattr(synth, name), atol=1e-9, err_msg=name)
    capsys.readouterr()


def test_learn_rows_held_needs_verdicts_and_rows_all_takes_every_row(tmp_path, capsys):
    from synergrasp.graspable.learning import training_rows
    from synergrasp.io import write_grasps

    hand = load_robot("barrett")
    grasps = replace(_grasps(hand, count=4), feasible=np.array([True, False, False, True]))
    assert len(training_rows(grasps)) == 2 and len(training_rows(grasps, "all")) == 4
    with pytest.raises(InvalidParameterError, match="physics verdicts"):
        training_rows(grasps, "held")
    held = replace(grasps, success=np.array([False, True, True, True]))
    np.testing.assert_array_equal(training_rows(held, "held").position, grasps.position[1:])
    with pytest.raises(InvalidParameterError, match="held rows to learn from. Got 0 of 4"):
        training_rows(replace(held, success=np.zeros(4, bool)), "held")
    write_grasps(tmp_path / "g.h5", grasps)
    assert main(["learn", str(tmp_path / "g.h5"), "--rows", "held", "--out", str(tmp_path / "m.h5")]) == 2
    assert "physics verdicts" in capsys.readouterr().err and not (tmp_path / "m.h5").exists()
