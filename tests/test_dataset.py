"""Datasets over many objects: listing objects, the index, shards that re-runs keep, failures recorded, a run
interrupted and resumed, parallel equal to serial."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.errors import InvalidParameterError
from synergrasp.io import read_grasps
from synergrasp.io.dataset_index import index_path, read_index
from synergrasp import parallel
from synergrasp.objects.collection import ObjectEntry, collect_objects
from synergrasp.parallel import run_ray_tasks
from synergrasp.pipeline.dataset import DatasetSettings, build_dataset, shard_path

CUBE = """v -0.03 -0.03 -0.03
v 0.03 -0.03 -0.03
v 0.03 0.03 -0.03
v -0.03 0.03 -0.03
v -0.03 -0.03 0.03
v 0.03 -0.03 0.03
v 0.03 0.03 0.03
v -0.03 0.03 0.03
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
"""
BROKEN = "v 0 0 0\nv 1 0 0\nf 1 2 3\n"  # a face on a vertex that is not there


def test_objects_are_collected_from_names_files_globs_folders_and_manifests(tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    for name in ("b.obj", "a.stl", "notes.txt"):
        (meshes / name).write_text(CUBE if name != "notes.txt" else "not an object")
    bench = meshes / "c_object"  # a DexGraspBench object folder is one object
    (bench / "mesh").mkdir(parents=True)
    (bench / "mesh" / "simplified.obj").write_text(CUBE)
    assert [e.spec for e in collect_objects([str(meshes)])] == [str(meshes / n) for n in ("a.stl", "b.obj",
                                                                                          "c_object")]
    assert [e.spec for e in collect_objects([str(meshes / "*.obj"), "sphere:diameter=0.05"])] == [
        str(meshes / "b.obj"), "sphere:diameter=0.05"]
    assert collect_objects([f"{meshes / 'b.obj'}?scale=0.5"]) == [ObjectEntry(f"{meshes / 'b.obj'}?scale=0.5")]
    (tmp_path / "objects.toml").write_text('[[object]]\nobject = "meshes/b.obj"\nscale = 2\ncount = 40\n\n'
                                           '[[object]]\nobject = "cylinder:diameter=0.05,height=0.2"\n')
    assert collect_objects([str(tmp_path / "objects.toml")]) == [
        ObjectEntry(f"{meshes / 'b.obj'}?scale=2", 40), ObjectEntry("cylinder:diameter=0.05,height=0.2")]
    (tmp_path / "objects.csv").write_text("object,count\nmeshes/a.stl,12\nbarrett_test_box,\n")
    assert collect_objects([str(tmp_path / "objects.csv")]) == [ObjectEntry(str(meshes / "a.stl"), 12),
                                                                 ObjectEntry("barrett_test_box")]
    keys = {e.key for e in collect_objects([str(meshes), "sphere:diameter=0.05", "sphere:diameter=0.06"])}
    assert len(keys) == 5 and all("/" not in key and ":" not in key for key in keys)


@pytest.mark.parametrize("arguments, message", [
    ([], "no objects"),
    (["{tmp}/missing.obj"], "does not exist"),
    (["{tmp}/*.ply"], "no object file"),
    (["sphere:diameter=0.05", "sphere:diameter=0.05"], "listed twice"),
    (["{tmp}/bad_count.csv"], "count must be a whole number"),
    (["{tmp}/bad_field.toml"], "unknown field 'mass'"),
    (["{tmp}/no_object.toml"], r"\[\[object\]\] tables"),
    (["{tmp}/scaled_spec.csv"], "scale applies to an object file"),
])
def test_a_bad_object_list_is_refused_in_one_line(tmp_path, arguments, message):
    (tmp_path / "bad_count.csv").write_text("object,count\nsphere:diameter=0.05,many\n")
    (tmp_path / "bad_field.toml").write_text('[[object]]\nobject = "sphere:diameter=0.05"\nmass = 1\n')
    (tmp_path / "no_object.toml").write_text('objects = ["sphere:diameter=0.05"]\n')
    (tmp_path / "scaled_spec.csv").write_text("object,scale\nsphere:diameter=0.05,2\n")
    with pytest.raises(InvalidParameterError, match=message):
        collect_objects([a.format(tmp=tmp_path) for a in arguments])


SPHERE, CYLINDER = ObjectEntry("sphere:diameter=0.07"), ObjectEntry("cylinder:diameter=0.05,height=0.2", 3)


def test_a_dataset_writes_a_shard_per_object_and_stage_and_an_index_that_re_runs_keep(tmp_path):
    """Two objects generated and validated, a broken mesh recorded as failed; the shards agree with the index;
    a re-run keeps every finished shard untouched and tries the failed object again."""
    broken = tmp_path / "broken.obj"
    broken.write_text(BROKEN)
    entries = [SPHERE, CYLINDER, ObjectEntry(str(broken))]
    settings = DatasetSettings(hand="barrett", trials=4, positions=2, restarts=1)
    result = build_dataset(entries, tmp_path / "ds", settings, workers=1)
    assert (result.ran, result.kept, result.failed, result.interrupted) == (5, 0, 1, False)
    index = read_index(index_path(tmp_path / "ds"))
    assert index == result.index and index.hand == "barrett"
    assert [(r.key, r.stage, r.status) for r in index.rows] == [
        (SPHERE.key, "generate", "done"), (SPHERE.key, "validate", "done"), (CYLINDER.key, "generate", "done"),
        (CYLINDER.key, "validate", "done"), (entries[2].key, "generate", "failed"),
        (entries[2].key, "validate", "pending")]
    assert index.row(entries[2].key, "generate").error.startswith("MeshError: ")
    for entry, trials in ((SPHERE, 4), (CYLINDER, 4)):  # the cylinder's 3 trials: 2 positions x 2 orientations
        generated = read_grasps(shard_path(tmp_path / "ds", entry, "generate"))
        validated = read_grasps(shard_path(tmp_path / "ds", entry, "validate"))
        row, checked = index.row(entry.key, "generate"), index.row(entry.key, "validate")
        assert generated.object == entry.spec and len(generated) == row.grasps == trials
        np.testing.assert_array_equal(generated.extra["trial"], np.arange(trials))
        assert row.feasible == int(generated.feasible.sum()) == len(validated) == checked.grasps
        np.testing.assert_array_equal(validated.position, generated.position[generated.feasible])
        assert checked.held == int(validated.success.sum())
        assert row.file == f"objects/{entry.key}/generate.h5"
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "ds" / "objects").rglob("*.h5")}
    again = build_dataset(entries, tmp_path / "ds", settings, workers=1)
    assert (again.ran, again.kept, again.failed) == (1, 4, 1)
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    more = build_dataset(entries[:1], tmp_path / "ds", DatasetSettings(hand="barrett", trials=6, positions=2,
                                                                       restarts=1, stages=("generate",)), workers=1)
    assert (more.ran, more.kept) == (1, 0) and len(read_grasps(shard_path(tmp_path / "ds", SPHERE, "generate"))) == 6
    with pytest.raises(InvalidParameterError, match="a dataset of hand 'barrett'"):
        build_dataset(entries[:1], tmp_path / "ds", DatasetSettings(hand="schunk_svh", trials=2), workers=1)


def test_a_file_edited_in_place_makes_its_shards_anew_and_the_others_are_kept(tmp_path):
    """The stage keys hold a digest of what the hand's and the objects' files hold, not only their names: a mesh
    rewritten with another size makes its object's shard anew; a file touched but not changed keeps it; an edited
    sidecar makes every shard anew."""
    import trimesh

    from synergrasp.robots import load_robot

    box = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.04, 0.06)).export(box)
    models = Path(load_robot("barrett").mjcf_path).parent
    mjcf, sidecar = tmp_path / "hand.xml", tmp_path / "hand.toml"
    mjcf.write_text((models / "barrett.xml").read_text())
    sidecar.write_text((models / "barrett.toml").read_text())
    entries = [ObjectEntry(str(box)), SPHERE]
    settings = DatasetSettings(hand=f"{mjcf}?sidecar={sidecar}", trials=2, positions=1, restarts=0,
                               stages=("generate",))
    folder = tmp_path / "ds"

    def run() -> tuple[int, int]:
        result = build_dataset(entries, folder, settings, workers=1)
        return result.ran, result.kept

    assert run() == (2, 0)
    before = read_grasps(shard_path(folder, entries[0], "generate"))
    box.write_bytes(box.read_bytes())  # the same bytes, written again
    assert run() == (0, 2)
    trimesh.creation.box(extents=(0.05, 0.04, 0.09)).export(box)
    assert run() == (1, 1)
    after = read_grasps(shard_path(folder, entries[0], "generate"))
    assert not np.array_equal(after.position, before.position)  # the taller box: other start poses
    sidecar.write_text(sidecar.read_text() + "\n# edited\n")
    assert run() == (2, 0)


def test_the_index_is_read_with_its_journal_whose_torn_last_line_is_left_out(tmp_path):
    """A run appends finished rows to the journal and rewrites the index now and then: a reader sees both, a line
    torn by a killed driver is skipped, and a rewrite empties the journal."""
    from synergrasp.io.dataset_index import DatasetIndex, IndexRow, append_journal, journal_path, write_index

    def row(key: str, status: str, grasps: int = 0) -> IndexRow:
        return IndexRow(f"sphere:diameter=0.0{key}", key, "generate", "", status, grasps, grasps // 2, -1, 1.5, "ab")

    path = index_path(tmp_path)
    write_index(path, DatasetIndex("barrett", (row("5", "pending"), row("6", "pending")), "2026-12-18T00:00:00+00:00"))
    append_journal(path, [row("6", "done", 40)])
    append_journal(path, [row("7", "failed")])
    with open(journal_path(path), "a") as journal:
        journal.write('{"object": "sphere:diameter=0.05", "key": "5", "stage": "gen')  # the driver killed here
    index = read_index(path)
    assert index.rows == (row("5", "pending"), row("6", "done", 40), row("7", "failed"))
    assert index.row("6", "generate").feasible == 20 and index.row("6", "validate") is None
    write_index(path, index)
    assert not journal_path(path).exists() and read_index(path) == index


def test_an_interrupted_dataset_resumes_from_its_finished_chunks_and_equals_one_never_interrupted(tmp_path,
                                                                                                  monkeypatch):
    """Ctrl-C in the second chunk of the first object: the index says partial, its shard keeps chunk 1; the next
    run solves only what is missing, and every shard equals that of a run never interrupted. At the default chunk
    size, a run in two worker processes equals one in this process. (A trial's last bit may depend on the size of
    its chunk, on AVX-512 machines: the reference runs with the test's chunk size.)"""
    from synergrasp.generate import engine

    monkeypatch.setattr(engine, "CHUNK_SIZE", 2)
    settings = DatasetSettings(hand="barrett", trials=4, positions=2, restarts=1, stages=("generate",))
    calls, interrupt_at = [], [2]
    original = engine._solve_chunk

    def interrupt_the_second(state, index):
        calls.append(index.tolist())
        if len(calls) in interrupt_at:
            interrupt_at.clear()
            raise KeyboardInterrupt
        return original(state, index)

    monkeypatch.setattr(engine, "_solve_chunk", interrupt_the_second)
    stopped = build_dataset([SPHERE, CYLINDER], tmp_path / "ds", settings, workers=1)
    assert stopped.interrupted
    assert [(r.key, r.status, r.grasps) for r in read_index(index_path(tmp_path / "ds")).rows] == [
        (SPHERE.key, "partial", 2), (CYLINDER.key, "pending", 0)]
    assert not read_grasps(shard_path(tmp_path / "ds", SPHERE, "generate")).attrs["complete"]
    calls.clear()
    resumed = build_dataset([SPHERE, CYLINDER], tmp_path / "ds", settings, workers=1)
    assert not resumed.interrupted and calls == [[2, 3], [0, 1], [2, 3]]  # the sphere's second chunk, the cylinder
    monkeypatch.setattr(engine, "_solve_chunk", original)
    build_dataset([SPHERE, CYLINDER], tmp_path / "whole", settings, workers=1)
    monkeypatch.undo()  # spawned workers see the default chunk size: so does the serial run they are compared with
    build_dataset([SPHERE, CYLINDER], tmp_path / "serial", settings, workers=1)
    build_dataset([SPHERE, CYLINDER], tmp_path / "parallel", settings, workers=2)
    for ours, theirs in (("ds", "whole"), ("serial", "parallel")):
        for entry in (SPHERE, CYLINDER):
            mine = read_grasps(shard_path(tmp_path / ours, entry, "generate"))
            other = read_grasps(shard_path(tmp_path / theirs, entry, "generate"))
            assert mine.attrs["complete"] and other.attrs["complete"]
            for column, value in other.columns().items():
                np.testing.assert_array_equal(mine.columns()[column], value, err_msg=f"{theirs} {column}")


def test_the_learn_stages_fit_one_basis_over_all_objects_and_a_graspable_space_per_object(tmp_path, capsys):
    """Every stage in two worker processes: the learn shards hold one synergy basis, the PCA of both objects'
    validated rows, and each object's mixture fitted in it as this process fits it; the synthesize shards are
    paper 2's protocol on those models. A re-run keeps everything; ``learn DIR`` with other settings re-learns
    and marks the synthesis it outdates pending."""
    from sklearn.decomposition import PCA

    from synergrasp.graspable.files import model_from_data
    from synergrasp.graspable.learning import learn_grasp_model
    from synergrasp.graspable.synthesis_run import synthesize_grasps
    from synergrasp.io import read_model
    from synergrasp.objects import get_object
    from synergrasp.pipeline.dataset import STAGES, LearnSettings
    from synergrasp.robots import load_robot

    entries = [SPHERE, ObjectEntry("cylinder:diameter=0.05,height=0.2")]
    learning = LearnSettings(rows="feasible", synthesis_trials=6)
    settings = DatasetSettings(hand="barrett", trials=12, positions=2, restarts=1, stages=STAGES, learning=learning)
    result = build_dataset(entries, tmp_path / "ds", settings, workers=2)
    assert (result.ran, result.failed) == (8, 0)
    validated = [read_grasps(shard_path(tmp_path / "ds", e, "validate")) for e in entries]
    joints = np.concatenate([v.joints for v in validated])
    pca = PCA(n_components=3).fit(joints)
    hand = load_robot("barrett")
    for entry, rows in zip(entries, validated):
        data = read_model(shard_path(tmp_path / "ds", entry, "learn"))
        model = model_from_data(data)
        np.testing.assert_allclose(np.abs(model.synergies_.components_), np.abs(pca.components_), atol=1e-10)
        np.testing.assert_allclose(model.synergies_.mean_, pca.mean_, atol=1e-12)
        alone = learn_grasp_model(rows, rows="all", synergy_basis=model.synergies_, workers=1)
        np.testing.assert_array_equal(model.space_.means_, alone.space_.means_)
        assert data.object == entry.spec and result.index.row(entry.key, "learn").grasps == len(rows)
        synthesized = read_grasps(shard_path(tmp_path / "ds", entry, "synthesize"))
        expected = synthesize_grasps(model, hand, get_object(entry.spec), hand_name="barrett",
                                     object_name=entry.spec, n_trials=6).grasps
        np.testing.assert_array_equal(synthesized.position, expected.position)
        assert result.index.row(entry.key, "synthesize").feasible == int(expected.feasible.sum())
    again = build_dataset(entries, tmp_path / "ds", settings, workers=1)
    assert (again.ran, again.kept) == (0, 8)
    assert main(["learn", str(tmp_path / "ds"), "--rows", "feasible", "--synergies", "2", "--workers", "1",
                 "--quiet"]) == 0
    assert "stages 6 done, 2 pending" in capsys.readouterr().out
    index = read_index(index_path(tmp_path / "ds"))
    assert [index.row(e.key, "synthesize").status for e in entries] == ["pending", "pending"]
    assert read_model(shard_path(tmp_path / "ds", SPHERE, "learn")).pca.components.shape[0] == 2
    from synergrasp.report.dataset import RENDER_SIZE, write_dataset_summary

    page = write_dataset_summary(tmp_path / "ds", index).read_text()
    for entry in entries:  # the table's counts are the index's, and each object with a feasible grasp is drawn
        generated, checked = index.row(entry.key, "generate"), index.row(entry.key, "validate")
        assert f"<td>{generated.feasible}/{generated.grasps}</td>" in page
        assert f"<td>{checked.held}/{checked.grasps}</td>" in page
    drawn = [e for e, v in zip(entries, validated) if len(v)]
    assert page.count("<img ") == len(drawn) > 0
    import base64
    import io

    from PIL import Image

    first = page.split("data:image/png;base64,")[1].split('"')[0]
    image = np.asarray(Image.open(io.BytesIO(base64.b64decode(first))).convert("RGB"))
    assert image.shape == (RENDER_SIZE[1], RENDER_SIZE[0], 3) and image.std() > 5  # a picture, not a blank
    for arguments, message in (([str(tmp_path / "ds"), "--out", "m.h5"], "'--out' option applies to a grasp file"),
                               ([str(tmp_path / "ds"), "--method", "gmr"], "'--method' option"),
                               ([str(tmp_path / "ds"), "--rows", "all"], "held or feasible rows"),
                               ([str(tmp_path)], "no dataset index")):
        assert main(["learn", *arguments]) == 2
        error = capsys.readouterr().err.strip()
        assert message in error and "\n" not in error


def test_mnn_train_learns_from_a_dataset_one_row_per_object_its_strongest_held_grasp(tmp_path, capsys):
    """``mnn train DIR``: each object with held grasps gives its largest-epsilon held grasp; its hand synergies are
    scikit-learn's PCA of every object's held postures, its pose coefficients paper 1's Cartesian synergies of the
    chosen poses, its inputs the object's size (a mesh's bounding box); the networks predict joints in the hand's
    limits for an object they did not see."""
    from sklearn.decomposition import PCA

    from synergrasp.ensemble.files import read_mnn
    from synergrasp.pipeline.dataset_networks import dataset_robot_grasps
    from synergrasp.robots import load_robot
    from synergrasp.spatial import matrix_to_quat
    from synergrasp.synergy.arm import CartesianSynergies

    (tmp_path / "cube.obj").write_text(CUBE)
    entries = [ObjectEntry(f"sphere:diameter={d}") for d in (0.06, 0.07, 0.08, 0.09)]
    entries.append(ObjectEntry(str(tmp_path / "cube.obj")))
    build_dataset(entries, tmp_path / "ds", DatasetSettings(hand="barrett", trials=8, positions=2, restarts=1),
                  workers=2)
    held = [(e, g.select(g.success)) for e in entries
            for g in [read_grasps(shard_path(tmp_path / "ds", e, "validate"))] if g.success.any()]
    best = [g.select([int(np.argmax(g.epsilon))]) for _, g in held]
    table = dataset_robot_grasps(tmp_path / "ds")
    assert table.columns["object_spec"] == tuple(e.spec for e, _ in held)
    joints = np.concatenate([b.joints for b in best])
    np.testing.assert_array_equal(table.columns["hand_motors"], joints)
    pca = PCA(n_components=3).fit(np.concatenate([g.joints for _, g in held]))
    np.testing.assert_allclose(np.abs(table.columns["hand_synergies"]), np.abs(pca.transform(joints)), atol=1e-9)
    position = np.concatenate([b.position for b in best])
    quaternion = matrix_to_quat(np.concatenate([b.rotation for b in best]))
    np.testing.assert_allclose(table.columns["arm_synergies"],
                               CartesianSynergies().fit(position, quaternion).transform(position, quaternion))
    dimensions = dict(zip(table.columns["object_spec"], table.columns["object_dimensions"]))
    np.testing.assert_allclose(dimensions[entries[-1].spec], [0.06, 0.06, 0.06])  # the cube: its bounding box
    np.testing.assert_allclose(dimensions[entries[1].spec], [0.07, 0.07, 0.0])
    assert table.columns["object_family"] == ("sphere",) * 4 + ("mesh",)

    nets = tmp_path / "nets.h5"
    assert main(["mnn", "train", str(tmp_path / "ds"), "--out", str(nets), "--nets", "3", "--json"]) == 0
    capsys.readouterr()
    networks = read_mnn(nets)
    hand = load_robot("barrett")
    assert networks.coupling.joint_names == tuple(hand.joint_names)
    assert main(["mnn", "predict", str(nets), "--object", "sphere:diameter=0.075", "--grasp", "power", "--json"]) == 0
    import json

    predicted = json.loads(capsys.readouterr().out)
    assert predicted["features"] == [0.075, 0.075, 0.0, 0.0]
    assert hand.within_limits(np.array([predicted["joints"][n] for n in hand.joint_names]))
    assert main(["mnn", "train", str(tmp_path), "--out", str(tmp_path / "x.h5")]) == 2
    error = capsys.readouterr().err.strip()
    assert "no dataset index" in error and "\n" not in error and not (tmp_path / "x.h5").exists()


def test_an_object_of_many_trials_is_generated_by_part_tasks_into_the_same_shard(tmp_path, monkeypatch):
    """330 trials (three chunks) in part tasks of one chunk each over two workers: the generate shard equals one
    task's trial by trial, the parts are gone and the index agrees."""
    from synergrasp.pipeline import dataset

    entries = [ObjectEntry("sphere:diameter=0.07", 330)]
    settings = DatasetSettings(hand="barrett", positions=3, restarts=0, stages=("generate",))
    monkeypatch.setattr(dataset, "PART_CHUNKS", 1)
    assert len(dataset._parts(settings, entries[0])) == 3
    parts = build_dataset(entries, tmp_path / "parts", settings, workers=2)
    monkeypatch.setattr(dataset, "PART_CHUNKS", 100)
    whole = build_dataset(entries, tmp_path / "whole", settings, workers=1)
    assert [(r.stage, r.status, r.grasps, r.feasible, r.held, r.settings) for r in parts.index.rows] == [
        (r.stage, r.status, r.grasps, r.feasible, r.held, r.settings) for r in whole.index.rows]
    assert parts.index.row(entries[0].key, "generate").grasps == 330
    assert not list((tmp_path / "parts").rglob("*.part*.h5"))
    ours = read_grasps(shard_path(tmp_path / "parts", entries[0], "generate")).columns()
    for column, value in read_grasps(shard_path(tmp_path / "whole", entries[0], "generate")).columns().items():
        np.testing.assert_array_equal(ours[column], value, err_msg=column)


def test_the_command_builds_shows_and_refuses_in_one_line(tmp_path, capsys):
    out = tmp_path / "ds"
    assert main(["dataset", "sphere:diameter=0.07", "--out", str(out), "--trials", "2", "--positions", "1",
                 "--restarts", "0", "--stages", "generate", "--workers", "1", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert f"{out}: 1 objects of barrett; stages 1 done" in printed
    assert main(["dataset", "--status", str(out), "--json"]) == 0
    import json

    status = json.loads(capsys.readouterr().out)
    assert status["statuses"] == {"done": 1} and status["stages"]["generate"]["grasps"] == 2
    assert "sphere:diameter=0.07" in (out / "summary.html").read_text()
    for arguments, message in ((["sphere:diameter=0.07"], "--out DIR is required"),
                               (["--out", str(out)], "give the OBJECTS"),
                               (["sphere:diameter=0.07", "--out", str(out), "--stages", "validate"], "leading part"),
                               (["--status", str(tmp_path)], "no dataset index"),
                               (["sphere:diameter=0.07", "--out", str(out), "--summary"], "goes with --status"),
                               (["sphere:diameter=0.07", "--out", str(out), "--hand", "nohand"], "nohand"),
                               (["sphere:diameter=0.07", "--out", str(tmp_path / "new"), "--ray", "127.0.0.1:9"],
                                "no Ray cluster at '127.0.0.1:9'")):
        assert main(["dataset", *arguments]) == 2
        error = capsys.readouterr().err.strip()
        assert error.startswith("synergrasp dataset: error:") and message in error and "\n" not in error
    assert not (tmp_path / "new").exists()


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.mark.slow
def test_a_dataset_on_a_local_ray_cluster_survives_a_killed_worker_and_equals_the_local_one(tmp_path):
    """20 objects on a real Ray cluster (``ray start --head`` on loopback, 2 CPUs): when the first object is done,
    a worker busy with another is killed; Ray runs its task again, the dataset completes, and its index and shards
    are those of the same objects run in two local processes, every object's shard once."""
    ray = pytest.importorskip("ray")
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    executable = Path(sys.executable).parent / "ray"
    port = _free_port()
    head = subprocess.Popen([str(executable), "start", "--head", "--block", "--node-ip-address", "127.0.0.1",
                             "--port", str(port), "--num-cpus", "2", "--include-dashboard", "false",
                             "--disable-usage-stats"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    entries = [ObjectEntry(f"sphere:diameter={0.04 + 0.005 * k:g}") for k in range(7)]
    entries += [ObjectEntry(f"cylinder:diameter={0.03 + 0.005 * k:g},height={0.1 + 0.02 * k:g}") for k in range(7)]
    entries += [ObjectEntry(f"box:length={0.04 + 0.01 * k:g},width=0.04,height=0.1") for k in range(6)]
    settings = DatasetSettings(hand="barrett", trials=4, positions=2, restarts=1, stages=("generate",))
    killed: list[int] = []

    def kill_a_busy_worker(done: int, total: int) -> None:
        if killed:
            return
        busy = subprocess.run(["pgrep", "-f", "ray::synergrasp_task"], capture_output=True, text=True).stdout.split()
        if busy:
            os.kill(int(busy[0]), signal.SIGKILL)
            killed.append(int(busy[0]))

    try:
        deadline = time.monotonic() + 120
        while True:  # the head answers
            try:
                ray.init(address=f"127.0.0.1:{port}", ignore_reinit_error=True)
                ray.shutdown()
                break
            except ConnectionError:
                assert time.monotonic() < deadline and head.poll() is None, "the Ray head did not start"
                time.sleep(1.0)
        on_ray = build_dataset(entries, tmp_path / "ray", settings, ray=f"127.0.0.1:{port}",
                               progress=kill_a_busy_worker)
        assert not parallel._RAY  # the run disconnected at its end
        # calls in a row share one connection and its workers, with what they imported and their one BLAS thread
        # a lambda travels by value: Ray's workers cannot import the tests
        worker_pid = lambda state: os.getpid()  # noqa: E731
        first, second = (run_ray_tasks(worker_pid, [()] * 4, address=f"127.0.0.1:{port}") for _ in range(2))
        assert set(second) <= set(first) and os.getpid() not in first
        parallel.close_workers()
    finally:
        head.send_signal(signal.SIGTERM)
        head.wait(timeout=60)
    assert killed and not on_ray.interrupted and (on_ray.ran, on_ray.failed) == (20, 0)
    here = build_dataset(entries, tmp_path / "here", settings, workers=2)
    assert [(r.key, r.status, r.grasps, r.feasible, r.settings) for r in on_ray.index.rows] == [
        (r.key, r.status, r.grasps, r.feasible, r.settings) for r in here.index.rows]
    assert sorted(p.relative_to(tmp_path / "ray") for p in (tmp_path / "ray").rglob("*") if p.is_file()) == sorted(
        p.relative_to(tmp_path / "here") for p in (tmp_path / "here").rglob("*") if p.is_file())
    for entry in entries:
        ours = read_grasps(shard_path(tmp_path / "ray", entry, "generate")).columns()
        for column, value in read_grasps(shard_path(tmp_path / "here", entry, "generate")).columns().items():
            np.testing.assert_array_equal(ours[column], value, err_msg=column)
