"""``learn``, ``synthesize`` and ``evaluate``: model files that reproduce the in-memory model, synthesized grasp files
that agree with the model and with the exact checks, the paper-2 table against ``synthesis_metrics``, bad input."""

from __future__ import annotations

import json
from dataclasses import replace

import h5py
import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.grasp.contacts import evaluate_grasps
from synergrasp.grasp.record import GraspSet
from synergrasp.graspable import initial_poses, synthesis_metrics
from synergrasp.graspable.files import model_from_data
from synergrasp.graspable.learning import learn_grasp_model
from synergrasp.graspable.synthesis_run import object_center, palm_frame, tolerances_from_attrs
from synergrasp.graspable.toy import toy_grasp_set
from synergrasp.io import read_grasps, read_model, write_grasps
from synergrasp.objects import get_object
from synergrasp.robots import load_robot

HAND = "barrett"
OBJECT = "cylinder:diameter=0.08,height=0.24"  # the toy set's cylinder
K_RANGE = ("--component-range", "1", "4")
TRIALS = 12
PAPER_KEYS = ("trials", "reached", "iterations_mean", "iterations_min", "iterations_max", "time_per_trial_ms",
              "kinematically_feasible", "distance_init_final_m", "distance_init_nearest_center_m")


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def toy_grasps(n_grasps: int = 240, feasible: np.ndarray | None = None) -> GraspSet:
    """The synthetic grasp set as a grasp file's rows, joints clipped into the Barrett hand's limits."""
    hand = load_robot(HAND)
    position, rotation, joints = toy_grasp_set(n_grasps, n_joints=hand.nj, random_state=1)
    joints = np.clip(joints, hand.joint_lower, hand.joint_upper)
    return GraspSet(hand=HAND, object=OBJECT, joint_names=hand.joint_names, position=position, rotation=rotation,
                    joints=joints, feasible=np.ones(n_grasps, bool) if feasible is None else feasible,
                    epsilon=np.full(n_grasps, 0.01), volume=np.full(n_grasps, 0.02),
                    penetration=np.zeros(n_grasps), contacts=np.full(n_grasps, 3))


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A toy grasp file, its synergy and gmr models, and one synthesis run of each."""
    folder = tmp_path_factory.mktemp("learning")
    paths = {name: folder / f"{name}.h5" for name in ("grasps", "synergy", "gmr", "synth", "gsynth")}
    write_grasps(paths["grasps"], toy_grasps())
    assert main(["learn", str(paths["grasps"]), *K_RANGE, "--out", str(paths["synergy"])]) == 0
    assert main(["learn", str(paths["grasps"]), "--method", "gmr", "--components", "3",
                 "--out", str(paths["gmr"])]) == 0
    for model, out in (("synergy", "synth"), ("gmr", "gsynth")):
        assert main(["synthesize", str(paths[model]), "--trials", str(TRIALS), "--seed", "3", "--quiet",
                     "--out", str(paths[out])]) == 0
    return paths


def test_learn_model_file_reproduces_the_in_memory_model(files, capsys):
    grasps = read_grasps(files["grasps"])
    in_memory = learn_grasp_model(grasps, component_range=(1, 4))
    data = read_model(files["synergy"])
    from_file = model_from_data(data)
    np.testing.assert_allclose(from_file.score_samples(grasps.position, grasps.rotation, grasps.joints),
                               in_memory.score_samples(grasps.position, grasps.rotation, grasps.joints),
                               rtol=1e-12, atol=1e-12)
    assert from_file.space_.threshold_ == pytest.approx(in_memory.space_.threshold_, abs=1e-12)
    assert (data.method, data.hand, data.object, data.joint_names) == ("synergy", HAND, OBJECT, grasps.joint_names)
    np.testing.assert_allclose(data.groups["bic"]["standard"], in_memory.space_.bic_standard_)
    np.testing.assert_allclose(data.groups["bic"]["paper"], in_memory.space_.bic_paper_)
    np.testing.assert_array_equal(data.groups["bic"]["n_components"], [1, 2, 3, 4])
    np.testing.assert_allclose(data.pca.explained_variance_ratio, in_memory.synergies_.explained_variance_ratio_)

    code, out, _ = run(capsys, "learn", files["grasps"], *K_RANGE, "--json", "--out", files["synergy"])
    report = json.loads(out)
    assert code == 0
    assert report["n_components"] == in_memory.space_.n_components_
    assert report["criterion"] == "standard BIC"
    assert report["n_components_by_criterion"] == in_memory.space_.n_components_by_criterion_
    np.testing.assert_allclose(report["explained_variance_ratio"], in_memory.synergies_.explained_variance_ratio_)


def test_learn_uses_only_the_feasible_rows(tmp_path):
    grasps = toy_grasps()
    feasible = np.arange(len(grasps)) % 3 != 0
    # Infeasible rows moved far away: they would change the model if they were used.
    moved = replace(grasps, position=np.where(feasible[:, None], grasps.position, grasps.position + 1.0),
                    feasible=feasible)
    write_grasps(tmp_path / "mixed.h5", moved)
    assert main(["learn", str(tmp_path / "mixed.h5"), "--components", "2", "--out", str(tmp_path / "m.h5")]) == 0
    expected = learn_grasp_model(grasps.select(feasible), n_components=2)
    model = model_from_data(read_model(tmp_path / "m.h5"))
    np.testing.assert_allclose(model.space_.means_, expected.space_.means_, atol=1e-12)
    assert read_model(tmp_path / "m.h5").attrs["training_grasps"] == int(feasible.sum())


@pytest.mark.parametrize("model_name, synth_name", [("synergy", "synth"), ("gmr", "gsynth")])
def test_synthesized_file_agrees_with_the_model_and_the_exact_checks(files, model_name, synth_name):
    model = model_from_data(read_model(files[model_name]))
    synth = read_grasps(files[synth_name])
    hand, obj = load_robot(HAND), get_object(OBJECT)
    assert len(synth) == TRIALS and (synth.hand, synth.object) == (HAND, OBJECT)
    np.testing.assert_array_equal(synth.reached, synth.log_likelihood >= model.space_.threshold_)
    # The stored likelihood is the model's likelihood of the stored grasp.
    np.testing.assert_allclose(model.score_samples(synth.position, synth.rotation, synth.joints),
                               synth.log_likelihood, atol=1e-8)
    assert (synth.synergies is not None) == (model_name == "synergy")
    if model_name == "gmr":
        np.testing.assert_array_equal(synth.iterations, 1)
    # The exact-check columns are evaluate_grasps' verdicts on the final grasps.
    checks = evaluate_grasps(hand, obj, synth.position, synth.rotation, synth.joints,
                             tolerances_from_attrs(synth.attrs))
    np.testing.assert_array_equal(synth.feasible, checks.feasible)
    np.testing.assert_array_equal(synth.contacts, checks.contacts)
    np.testing.assert_allclose(synth.penetration, checks.penetration)
    np.testing.assert_allclose(synth.epsilon, checks.epsilon)
    # Paper 2's protocol: palm points inside the 0.4 m ball, the approach axis pointing at the object centre.
    approach, palm = palm_frame(hand)
    palm_points = synth.init_position + synth.init_rotation @ palm
    to_centre = object_center(obj) - palm_points
    assert np.all(np.linalg.norm(to_centre, axis=1) <= 0.4 + 1e-12)
    facing = np.einsum("nij,j->ni", synth.init_rotation, approach)
    np.testing.assert_allclose(np.einsum("ni,ni->n", facing, to_centre), np.linalg.norm(to_centre, axis=1),
                               rtol=1e-9)
    assert synth.attrs["time_per_trial_ms"] > 0


@pytest.mark.parametrize("model_name, synth_name", [("synergy", "synth"), ("gmr", "gsynth")])
def test_evaluate_json_is_synthesis_metrics_of_the_same_protocol(files, capsys, model_name, synth_name):
    code, out, _ = run(capsys, "evaluate", files[synth_name], "--json")
    table = json.loads(out)
    assert code == 0 and set(PAPER_KEYS) <= set(table)
    # The same protocol run in memory: same start poses, same synthesis, synthesis_metrics directly.
    model = model_from_data(read_model(files[model_name]))
    hand, obj = load_robot(HAND), get_object(OBJECT)
    approach, palm = palm_frame(hand)
    position, rotation = initial_poses(TRIALS, approach, palm, 0.4, object_center(obj), random_state=3)
    result = model.synthesize(position, rotation, center=object_center(obj))  # one call for both kinds of model
    metrics = synthesis_metrics(result, model.component_positions(), hand.joint_lower, hand.joint_upper)
    for key in ("trials", "reached", "iterations_min", "iterations_max", "kinematically_feasible"):
        assert table[key] == getattr(metrics, key)
    assert table["iterations_mean"] == pytest.approx(metrics.iterations_mean)
    for key in ("distance_init_final_m", "distance_init_nearest_center_m"):
        assert table[key]["mean"] == pytest.approx(getattr(metrics, f"{key}_mean"), abs=1e-12)
        assert table[key]["std"] == pytest.approx(getattr(metrics, f"{key}_std"), abs=1e-12)
    synth = read_grasps(files[synth_name])
    assert table["time_per_trial_ms"] == pytest.approx(synth.attrs["time_per_trial_ms"])
    assert table["feasible_fraction"] == pytest.approx(synth.feasible.mean())
    assert table["epsilon_positive_fraction"] == pytest.approx((synth.epsilon > 0).mean())

    code, text, _ = run(capsys, "evaluate", files[synth_name])
    assert code == 0 and all(key in text for key in PAPER_KEYS)


def test_evaluate_recheck_recomputes_the_stored_exact_checks(files, capsys):
    _, stored, _ = run(capsys, "evaluate", files["synth"], "--json")
    code, rechecked, _ = run(capsys, "evaluate", files["synth"], "--json", "--recheck")
    assert code == 0 and json.loads(rechecked) == json.loads(stored)


def test_evaluate_of_a_generated_file_gives_the_generation_table(tmp_path, capsys):
    grasps = toy_grasps(60, feasible=np.arange(60) % 4 != 0)
    grasps = replace(grasps, epsilon=np.linspace(0.0, 0.1, 60), contacts=np.arange(60) % 5,
                     penetration=np.linspace(0.0, 0.004, 60))
    write_grasps(tmp_path / "g.h5", grasps)
    code, out, _ = run(capsys, "evaluate", tmp_path / "g.h5", "--json")
    table = json.loads(out)
    assert code == 0 and table["kind"] == "generation" and "reached" not in table
    assert (table["trials"], table["feasible"]) == (60, 45)
    assert table["feasible_fraction"] == pytest.approx(0.75)
    assert table["penetration_ok_fraction"] == pytest.approx(np.mean(grasps.penetration <= 1e-3))
    assert table["contacts_ok_fraction"] == pytest.approx(np.mean(grasps.contacts >= 3))
    assert table["epsilon_positive_fraction"] == pytest.approx(59 / 60)
    assert table["epsilon_feasible"]["mean"] == pytest.approx(grasps.epsilon[grasps.feasible].mean())
    assert table["penetration_m"]["max"] == pytest.approx(0.004)


def _nan_grasp_file(path) -> None:
    write_grasps(path, toy_grasps(30))
    with h5py.File(path, "r+") as handle:
        handle["joints"][3, 1] = np.nan


@pytest.mark.parametrize("case", ["model_to_learn", "no_feasible", "nan_in_file", "nan_radius", "zero_trials",
                                  "grasps_to_synthesize", "synergies_with_gmr"])
def test_bad_input_gives_one_line_exit_2_and_no_output(files, tmp_path, capsys, case):
    out = tmp_path / "out.h5"
    if case == "model_to_learn":
        argv = ["learn", files["synergy"]]
    elif case == "no_feasible":
        write_grasps(tmp_path / "none.h5", toy_grasps(30, feasible=np.zeros(30, bool)))
        argv = ["learn", tmp_path / "none.h5"]
    elif case == "nan_in_file":
        _nan_grasp_file(tmp_path / "nan.h5")
        argv = ["learn", tmp_path / "nan.h5"]
    elif case == "nan_radius":
        argv = ["synthesize", files["synergy"], "--radius", "nan"]
    elif case == "zero_trials":
        argv = ["synthesize", files["synergy"], "--trials", "0"]
    elif case == "grasps_to_synthesize":
        argv = ["synthesize", files["grasps"]]
    else:
        argv = ["learn", files["grasps"], "--method", "gmr", "--synergies", "2"]
    code, stdout, err = run(capsys, *argv, "--out", out)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists() and not list(tmp_path.glob(".out.h5*"))
    expected = {"no_feasible": "feasible", "nan_in_file": "finite", "nan_radius": "radius",
                "zero_trials": "n_trials", "model_to_learn": "synergrasp.grasps", "synergies_with_gmr": "synergies",
                "grasps_to_synthesize": "synergrasp.model"}[case]
    assert expected in err
