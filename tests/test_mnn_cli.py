"""``synergrasp mnn train | evaluate | predict``: round trips through the files, one-line errors with exit code 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
from _mnn_data import synthetic_robot_grasps

from synergrasp.cli.main import main
from synergrasp.ensemble import evaluate_grasp_networks, predict_grasp
from synergrasp.ensemble.files import read_mnn
from synergrasp.io.robot_grasps import write_robot_grasps

NETS = 4


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("mnn")
    grasps, model = folder / "robot_grasps.h5", folder / "mnn.h5"
    write_robot_grasps(grasps, synthetic_robot_grasps())
    assert main(["mnn", "train", str(grasps), "--out", str(model), "--nets", str(NETS)]) == 0
    return grasps, model


def _json(capsys, argv):
    capsys.readouterr()
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_evaluate_reports_figure_3(files, capsys, tmp_path):
    figure = tmp_path / "fig3.png"
    result = _json(capsys, ["mnn", "evaluate", str(files[1]), "--json", "--figure", str(figure)])
    expected = evaluate_grasp_networks(read_mnn(files[1]))
    for part in ("hand", "arm"):
        individual = np.array(result[f"mse_individual_{part}"])
        assert individual.shape == (NETS,)
        np.testing.assert_allclose(individual, getattr(expected, f"mse_individual_{part}"))
        assert result[f"mse_ensemble_{part}"] <= individual.mean()
        ratio = individual.min() / result[f"mse_ensemble_{part}"]
        assert result[f"ratio_best_network_to_ensemble_{part}"] == pytest.approx(ratio)
        assert result[f"ensemble_10x_better_{part}"] == (ratio >= 10)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_predict_round_trip(files, capsys):
    spec = "cylinder:diameter=0.05,height=0.2"
    result = _json(capsys, ["mnn", "predict", str(files[1]), "--object", spec, "--grasp", "power", "--json"])
    expected = predict_grasp(read_mnn(files[1]), spec, "power")
    np.testing.assert_allclose(result["hand_synergies"], expected.hand_synergies)
    np.testing.assert_allclose(list(result["joints"].values()), expected.joints)
    assert len(result["joints"]) == 20 and len(result["motors"]) == 9
    np.testing.assert_allclose(result["palm_position"], expected.palm_position)
    np.testing.assert_allclose(result["palm_quaternion"], expected.palm_quaternion)


@pytest.mark.parametrize("argv, message", [
    (["predict", "{model}", "--object", "cylinder:diam=0.05", "--grasp", "power"], "unknown key 'diam'"),
    (["predict", "{model}", "--object", "cone:diameter=0.05", "--grasp", "power"], "unknown object family 'cone'"),
    (["predict", "{model}", "--object", "sphere:diameter=-1", "--grasp", "power"], "positive number"),
    (["predict", "{model}", "--object", "sphere", "--grasp", "lateral"], "unknown grasp type for a sphere 'lateral'"),
    (["evaluate", "{grasps}"], "not a synergrasp.mnn file"),
    (["predict", "{grasps}", "--object", "sphere", "--grasp", "power"], "not a synergrasp.mnn file"),
    (["train", "{model}", "--out", "{out}"], "not a synergrasp.robot_grasps file"),
    (["train", "{grasps}", "--out", "{out}", "--nets", "0"], "'n_networks'"),
])
def test_errors_are_one_line_with_exit_2_and_no_output(files, capsys, tmp_path, argv, message):
    out = tmp_path / "out.h5"
    argv = [a.format(model=files[1], grasps=files[0], out=out) for a in argv]
    capsys.readouterr()
    assert main(["mnn", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and message in captured.err and captured.err.count("\n") == 1
    assert not out.exists() and not list(tmp_path.glob(".out.h5*"))
