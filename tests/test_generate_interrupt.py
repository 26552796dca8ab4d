"""Ctrl-C during `synergrasp generate`: the finished trials are kept in a valid file marked incomplete, exit 130."""

from __future__ import annotations

import numpy as np

import synergrasp.generate.engine as engine
from synergrasp.cli import main
from synergrasp.grasp.contacts import evaluate_grasps
from synergrasp.io import read_grasps
from synergrasp.objects import get_object
from synergrasp.robots import load_robot


def test_interrupted_generation_keeps_the_finished_chunks(tmp_path, monkeypatch, capsys, ctrl_c_after):
    monkeypatch.setattr(engine, "CHUNK_SIZE", 4)
    ctrl_c_after(4)  # the first chunk
    out = tmp_path / "grasps.h5"
    code = main(["generate", "--hand", "barrett", "--object", "sphere:diameter=0.08", "--positions", "1",
                 "--orientations", "12", "--restarts", "0", "--workers", "1", "--quiet", "--out", str(out)])
    assert code == 130
    assert "interrupted" in capsys.readouterr().err
    grasps = read_grasps(out)
    assert len(grasps) == 4 and grasps.attrs["complete"] is False or grasps.attrs["complete"] == 0
    assert bool(grasps.attrs["interrupted"])
    # The kept rows are real, finished trials: their feasible flags are the exact checks of their poses.
    checks = evaluate_grasps(load_robot("barrett"), get_object("sphere:diameter=0.08"), grasps.position,
                             grasps.rotation, grasps.joints)
    np.testing.assert_array_equal(checks.feasible, grasps.feasible)
    assert [p.name for p in tmp_path.iterdir()] == ["grasps.h5"]  # no temporary file left


def test_generate_run_again_goes_on_from_the_interrupted_run_and_equals_one_never_interrupted(tmp_path, monkeypatch,
                                                                                             capsys, ctrl_c_after):
    """The same command again on the interrupted run's file solves only the chunks it lacks: the file then equals
    one run never interrupted; other settings (another seed) or other code start anew."""
    monkeypatch.setattr(engine, "CHUNK_SIZE", 4)
    out, whole = tmp_path / "grasps.h5", tmp_path / "whole.h5"
    command = ["generate", "--hand", "barrett", "--object", "sphere:diameter=0.08", "--positions", "1",
               "--orientations", "12", "--restarts", "0", "--workers", "1", "--quiet"]
    assert main([*command, "--out", str(whole)]) == 0
    ctrl_c_after(4)
    assert main([*command, "--out", str(out)]) == 130
    ctrl_c_after(None)
    capsys.readouterr()
    assert main([*command, "--out", str(out)]) == 0
    assert "going on from the 4 trials of the interrupted run" in capsys.readouterr().err
    resumed, expected = read_grasps(out), read_grasps(whole)
    for column in ("position", "rotation", "joints", "feasible", "epsilon"):
        np.testing.assert_array_equal(getattr(resumed, column), getattr(expected, column), err_msg=column)
    assert resumed.attrs["complete"] and not resumed.attrs["interrupted"]
    ctrl_c_after(4)
    assert main([*command, "--out", str(out)]) == 130
    ctrl_c_after(None)
    capsys.readouterr()
    assert main([*command, "--seed", "1", "--out", str(out)]) == 0
    assert "going on" not in capsys.readouterr().err and len(read_grasps(out)) == 12
    ctrl_c_after(4)
    assert main([*command, "--out", str(out)]) == 130
    ctrl_c_after(None)
    capsys.readouterr()
    monkeypatch.setattr(engine, "code_version", lambda: "other code")  # the same command, after an upgrade
    assert main([*command, "--out", str(out)]) == 0
    assert "going on" not in capsys.readouterr().err and read_grasps(out).attrs["code_version"] == "other code"


def test_a_terminated_generation_keeps_the_finished_chunks(tmp_path):
    """SIGTERM (kill, timeout, a scheduler's time limit) ends a run as Ctrl-C does: sent once the first of three
    chunks has finished, the file holds the finished chunks' trials, marked incomplete, and the exit code is 130."""
    import signal
    import subprocess
    import sys

    out = tmp_path / "grasps.h5"
    process = subprocess.Popen(
        [sys.executable, "-m", "synergrasp", "generate", "--hand", "barrett", "--object", "sphere:diameter=0.08",
         "--positions", "3", "--orientations", str(engine.CHUNK_SIZE), "--restarts", "0", "--workers", "1",
         "--out", str(out)], stderr=subprocess.PIPE, text=True)
    for line in process.stderr:  # a line at each tenth of the trials done; the first comes after the first chunk
        if "generate:" in line:
            break
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    grasps = read_grasps(out)
    assert len(grasps) in (engine.CHUNK_SIZE, 2 * engine.CHUNK_SIZE) and not grasps.attrs["complete"]
    assert f"kept the {len(grasps)} finished trials" in err and "Traceback" not in err


def test_ctrl_c_to_the_whole_process_group_is_one_line_from_the_parent_alone(tmp_path):
    """A terminal's Ctrl-C reaches the workers too: they ignore it, the parent ends the run; no worker traceback."""
    import os
    import signal
    import subprocess
    import sys

    out = tmp_path / "grasps.h5"
    process = subprocess.Popen(
        [sys.executable, "-m", "synergrasp", "generate", "--hand", "barrett", "--object", "sphere:diameter=0.08",
         "--positions", "4", "--orientations", str(engine.CHUNK_SIZE), "--restarts", "0", "--workers", "2",
         "--out", str(out)], stderr=subprocess.PIPE, text=True, start_new_session=True)
    for line in process.stderr:
        if "generate:" in line:
            break
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert err.strip().splitlines() == [f"synergrasp generate: interrupted; kept the {len(read_grasps(out))} "
                                        "finished trials"], err
