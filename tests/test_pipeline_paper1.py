"""Paper 1's demo pipeline on a tiny run: metrics that agree with the files, resumed runs that redo nothing, the
parallel experiment equal to the serial one, and the training objects stored in the model file."""

from __future__ import annotations

import base64
import json
import re
import shutil
from dataclasses import replace

import h5py
import numpy as np
import pytest

from synergrasp.ensemble import evaluate_grasp_networks
from synergrasp.ensemble.files import read_mnn, write_mnn
from synergrasp.experiment import ReachOptions, run_experiment, training_objects
from synergrasp.io.robot_grasps import read_robot_grasps
from synergrasp.pipeline import Paper1Settings, run_demo
from synergrasp.progress import Console

GRASPS = (("cylinder:diameter=0.0372,height=0.233194", "precision"), ("sphere:diameter=0.0615", "power"))
TINY = Paper1Settings(subjects=2, demonstrations=10, networks=4, grasps=GRASPS,
                      reach=ReachOptions(close_time=1.0, hold_time=0.3), workers=2)
PAPER2_FILES = ("grasps.h5", "model.h5", "gmr_model.h5", "synth.h5", "gmr_synth.h5", "grasps_physics.h5")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo1")
    lines: list[str] = []
    metrics = run_demo(out, paper=1, paper1=TINY, console=Console(write=lines.append))
    return out, metrics, lines


@pytest.mark.slow
def test_metrics_agree_with_the_files(run):
    out, metrics, _ = run
    p1 = json.loads((out / "metrics.json").read_text())["paper1"]
    assert p1 == json.loads(json.dumps(metrics["paper1"], default=float))
    grasps = read_robot_grasps(out / "robot_grasps.h5")
    assert p1["demonstrations"]["count"] == len(grasps) == 10
    assert sum(p1["demonstrations"]["families"].values()) == 10
    mapping = p1["mapping"]
    assert mapping["fingertip_error_m"]["synergy_clik"]["mean"] == pytest.approx(
        np.mean(grasps.columns["synergy_fingertip_error"]))
    assert mapping["arm"]["human_like"]["elbow_error"]["max"] == pytest.approx(
        np.max(grasps.columns["elbow_error_human_like"]))
    assert mapping["hand_synergy_variance_ratio"] == pytest.approx(
        grasps.attrs["hand_synergy_explained_variance_ratio"])
    assert mapping["placed_holding"] == int(grasps.columns["physics_hold"].sum()) == len(grasps.held())
    evaluation = evaluate_grasp_networks(read_mnn(out / "mnn.h5"))
    assert p1["networks"]["networks"] == 4
    assert p1["networks"]["hand"]["mse_individual"] == pytest.approx(evaluation.mse_individual_hand)
    assert p1["networks"]["arm"]["ratio_best_network_to_ensemble"] == pytest.approx(evaluation.ratio_arm)
    records = json.loads((out / "experiment.json").read_text())
    assert [(g["object"], g["grasp"]) for g in records["grasps"]] == list(GRASPS)
    assert p1["experiment"]["success_rate"] == pytest.approx(np.mean([g["success"] for g in records["grasps"]]))
    assert p1["experiment"]["success_rate_without_correction"] == pytest.approx(
        np.mean([g["success_without_correction"] for g in records["grasps"]]))


@pytest.mark.slow
def test_report_has_the_paper1_section_and_no_paper2_files(run):
    out, metrics, _ = run
    assert "paper2" not in metrics and "robots" not in metrics
    assert not any((out / name).exists() for name in PAPER2_FILES)
    html = (out / "report.html").read_text()
    assert "Paper 1: Learning Grasps in a Synergy-based Framework" in html and "Paper 2" not in html
    assert ">38<" in html  # the paper's number of demonstrations stands beside ours
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    # fig. 3, the mapping errors, and the renders of a precision grasp (the cylinder) and of a sphere grasp
    assert len(images) == 4
    assert all(base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n" for data in images)
    assert {p.name for p in (out / "figures").iterdir()} == {
        "paper1_fig3_networks.png", "paper1_mapping_errors.png", "paper1_fig4_precision_grasp.png",
        "paper1_fig6_sphere_grasp.png"}


@pytest.mark.slow
def test_a_second_run_keeps_every_step(run):
    out, metrics, _ = run
    files = [p for p in out.rglob("*") if p.is_file() and p.name not in ("metrics.json", "report.html")]
    before = {p: p.stat().st_mtime_ns for p in files}
    lines: list[str] = []
    again = run_demo(out, paper=1, paper1=TINY, console=Console(write=lines.append))
    assert {p: p.stat().st_mtime_ns for p in files} == before
    assert sum("kept" in line for line in lines) == 4  # demonstrate, map, networks, experiment
    assert again["paper1"]["experiment"] == metrics["paper1"]["experiment"]


@pytest.mark.slow
def test_a_changed_setting_recomputes_what_depends_on_it(run, tmp_path):
    """A longer hold changes the experiment's key only: the demonstrations, the mapping and the networks are kept,
    the experiment and its renders are made again; the workers do not count."""
    out, _, _ = run
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    kept = {name: (copy / name).stat().st_mtime_ns for name in ("robot_grasps.h5", "mnn.h5")}
    lines: list[str] = []
    changed = replace(TINY, reach=replace(TINY.reach, hold_time=0.4), workers=1)
    run_demo(copy, paper=1, paper1=changed, console=Console(write=lines.append))
    assert [line.split(":")[0] for line in lines if "kept" in line] == ["demonstrate", "map", "networks"]
    assert {name: (copy / name).stat().st_mtime_ns for name in kept} == kept
    assert (copy / "experiment.json").stat().st_mtime_ns > (out / "experiment.json").stat().st_mtime_ns
    assert "at the end of the 0.4 s hold" in (copy / "report.html").read_text()


@pytest.mark.slow
def test_parallel_experiment_equals_the_serial_one(run):
    out, _, _ = run
    networks = read_mnn(out / "mnn.h5")
    serial = run_experiment(networks, GRASPS, options=TINY.reach, workers=1)
    recorded = json.loads((out / "experiment.json").read_text())  # written by 2 worker processes
    # the same outcomes in the same order, and the same distances to the last bit (JSON keeps a float's digits)
    assert serial.to_dict()["grasps"] == recorded["grasps"]


def test_training_objects_round_trip_through_the_model_file(tmp_path):
    from _mnn_data import synthetic_robot_grasps

    from synergrasp.ensemble import HandCoupling, train_grasp_networks
    from synergrasp.robots import load_robot

    grasps = synthetic_robot_grasps()
    networks = train_grasp_networks(grasps, HandCoupling.from_robot(load_robot("schunk_svh")), 2)
    specs = grasps.columns["object_spec"]
    held = set(networks.held_out.object_spec)
    assert networks.training_objects == tuple(sorted(set(specs) - held))
    path = tmp_path / "mnn.h5"
    write_mnn(path, networks)
    assert read_mnn(path).training_objects == networks.training_objects
    # the stored objects decide what was seen, over the database given
    assert training_objects(read_mnn(path), ["sphere:diameter=0.05"]) == networks.training_objects
    with h5py.File(path, "a") as handle:  # a file written before the training objects were stored
        del handle["training"]
    old = read_mnn(path)
    assert old.training_objects == ()
    assert training_objects(old, specs) == networks.training_objects


def _hdf5_contents(path) -> dict:
    """Every dataset and attribute of an HDF5 file, by path, as NumPy values."""
    contents: dict = {}

    def visit(name, item):
        if isinstance(item, h5py.Dataset):
            contents[name] = item[()]
        for key, value in item.attrs.items():
            contents[f"{name}@{key}"] = value

    with h5py.File(path, "r") as handle:
        visit("/", handle)
        handle.visititems(visit)
    return contents


def _same(a, b) -> bool:
    """Equal to the bit (numbers, NaN where NaN) or equal as text."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind in "fciub" and b.dtype.kind in "fciub":
        return a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
    return a.tolist() == b.tolist()


@pytest.mark.slow
def test_a_serial_run_writes_the_same_files(run, tmp_path):
    """The same settings in one process give the run of two worker processes to the bit: the mapping, the placement
    in physics, the networks and the experiment (issue 19: the same result every run, whatever the worker count)."""
    out, metrics, _ = run
    serial = run_demo(tmp_path, paper=1, paper1=replace(TINY, workers=1), console=Console(write=lambda line: None))
    for name in ("robot_grasps.h5", "mnn.h5"):
        parallel, alone = _hdf5_contents(out / name), _hdf5_contents(tmp_path / name)
        assert parallel.keys() == alone.keys()
        different = [key for key in parallel if not _same(parallel[key], alone[key])]
        assert different == [], name
    timeless = [{key: value for key, value in json.loads((folder / "experiment.json").read_text()).items()
                 if key != "wall_time_s"} for folder in (out, tmp_path)]
    assert timeless[0] == timeless[1]
    for part in ("demonstrations", "mapping", "networks", "experiment"):
        assert {key: value for key, value in serial["paper1"][part].items() if key != "wall_time_s"} == {
            key: value for key, value in metrics["paper1"][part].items() if key != "wall_time_s"}


@pytest.mark.slow
def test_further_seeds_run_the_pipeline_anew_and_the_report_shows_each(run, tmp_path):
    """A second demonstration seed runs the whole pipeline again in OUT/seeds/seed1 (the first seed's steps are
    kept); the metrics, the status block and the report show the experiment of each seed and the spread."""
    from synergrasp.demonstration.folder import HAND_FILE
    from synergrasp.io.demonstration import read_hand_recording
    from synergrasp.report.status import status_block

    out, metrics, _ = run
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    lines: list[str] = []
    again = run_demo(copy, paper=1, paper1=replace(TINY, further_seeds=(1, 0)), console=Console(write=lines.append))
    assert [line.split(":")[0] for line in lines if line.endswith(", kept")][:4] == [
        "demonstrate", "map", "networks", "experiment"]  # seed 0's steps, then seed 1's made anew
    seeds = again["paper1"]["seeds"]
    assert [o["seed"] for o in seeds] == [0, 1]  # seed 0 is the run itself, given twice
    assert seeds[0]["success"] == [g["success"] for g in metrics["paper1"]["experiment"]["grasps"]]
    recorded = json.loads((copy / "seeds" / "seed1" / "experiment.json").read_text())["grasps"]
    assert seeds[1]["success"] == [g["success"] for g in recorded]
    assert seeds[1]["success_without_correction"] == [g["success_without_correction"] for g in recorded]
    first = read_hand_recording(copy / "demonstrations" / HAND_FILE)
    second = read_hand_recording(copy / "seeds" / "seed1" / "demonstrations" / HAND_FILE)
    assert not np.array_equal(first.fingertips, second.fingertips)  # another seed, other demonstrations
    held = [sum(o["success"]) for o in seeds]
    html = (copy / "report.html").read_text()
    assert "The experiment over 2 demonstration seeds" in html
    assert f"mean {np.mean(held):.1f}, {min(held)}-{max(held)}" in html
    block = status_block(json.loads((copy / "metrics.json").read_text()))
    assert f"Over demonstration seeds 0, 1, each run anew: held of 2 with the control {held[0]}, {held[1]}" in block
