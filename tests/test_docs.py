"""The documents a new user reads: the README's two set-up commands, CI running the same test command, and the
published numbers, which must be those the kept demo metrics say (docs/status.md and the README are written from
docs/metrics.json by synergrasp.report.status)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from synergrasp.errors import FileFormatError
from synergrasp.report.status import (BLOCKS, COMPARE_COPY, benchmarks_block, main, readme_block, read_metrics,
                                      replace_block, stale_blocks, status_block)

ROOT = Path(__file__).resolve().parents[1]


def _setup_commands() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    setup = readme.split("## Set-up", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```\n(.+?)\n```", setup)


def test_the_readme_holds_two_setup_commands_and_ci_runs_the_test_one():
    install_and_demo, install_and_test = _setup_commands()
    assert "-c constraints.txt" in install_and_demo and install_and_demo.endswith("synergrasp demo --out synergrasp-demo")
    assert "-c constraints.txt" in install_and_test and "pytest" in install_and_test
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line and not line.startswith("#")]
    assert install_and_test in ci


def test_every_pin_in_constraints_is_exact():
    pins = [line for line in (ROOT / "constraints.txt").read_text().splitlines() if line and not line.startswith("#")]
    assert pins and all(re.fullmatch(r"[a-z0-9._-]+==[0-9][\w.+-]*", pin) for pin in pins)
    assert any(pin.startswith("mujoco==") for pin in pins)


def test_the_published_numbers_are_those_of_the_kept_metrics():
    metrics = read_metrics(ROOT / "docs" / "metrics.json")
    compare = read_metrics(ROOT / COMPARE_COPY) if (ROOT / COMPARE_COPY).exists() else None
    assert stale_blocks(metrics, compare, ROOT) == []


def _fixture_metrics() -> dict:
    """The metrics of a tiny run of both papers, with the fields the status pages read."""
    grasps = [{"object": "sphere:diameter=0.07", "grasp": "power", "seen_in_training": True, "success": True,
               "success_without_correction": False},
              {"object": "cylinder:diameter=0.05,height=0.2", "grasp": "precision", "seen_in_training": False,
               "success": False, "success_without_correction": False}]
    summary = {"mean": 0.0123, "max": 0.25}
    arm = {"palm_position_error": summary}
    return {
        "synergrasp_version": "0.1.0",
        "environment": {"date_utc": "2026-12-17 12:00", "python": "3.11.7",
                        "machine": {"cpu": "Test CPU", "cores": 2, "memory_gib": 23.5, "os": "Linux"},
                        "packages": {"mujoco": "4.1.0", "numpy": "2.4.6"},
                        "blas": [{"internal_api": "openblas", "version": "0.3", "num_threads": 2}]},
        "step_seconds": {"paper 1: map": 65.0, "paper 2: generate": 61.0},
        "paper1": {"demonstrations": {"count": 6, "subjects": 2, "families": {"sphere": 4, "cylinder": 2}},
                   "mapping": {"fingertip_error_m": {"motor_clik": summary, "synergy_clik": summary},
                               "arm": {"direct": arm, "human_like": arm}, "placed_holding": 5,
                               "hand_synergy_variance_ratio": [0.5, 0.2, 0.1],
                               "arm_synergy_variance_ratio": {"position": 0.8, "orientation": 0.99}},
                   "networks": {"networks": 4, "hand": {"mse_ensemble": 0.02, "ratio_best_network_to_ensemble": 0.6},
                                "arm": {"mse_ensemble": 3e-4, "ratio_best_network_to_ensemble": 0.2}},
                   "experiment": {"grasps": grasps}, "paper": {"best_network_to_ensemble_mse": 10}},
        "paper2": {"generation": {"trials": 40, "feasible": 30},
                   "learning": {"n_components": 3, "criterion": "standard BIC", "n_components_by_criterion": {"paper": 3},
                                "explained_variance_ratio": [0.6, 0.2, 0.1]},
                   "synthesis": {"trials": 8, "reached": 8, "iterations_min": 0, "iterations_max": 4,
                                 "time_per_trial_ms": 0.05, "kinematically_feasible": 8, "feasible_fraction": 0.875,
                                 "distance_init_final_m": {"mean": 0.3}, "distance_init_nearest_center_m": {"mean": 0.4}},
                   "gmr": {"trials": 8, "reached": 5, "kinematically_feasible": 7, "time_per_trial_ms": 0.01,
                           "feasible_fraction": 0.5},
                   "physics_success_rate": {"generated_feasible": 0.75, "synthesized_preshapes": 0.0,
                                            "synthesized": 0.625, "gmr_preshapes": 0.0, "gmr_synthesized": 0.25},
                   "physics_generated_tested": 4, "generate_wall_time_s": 61.0,
                   "paper": {"feasible": [2674, 3185], "synergy_variance": 0.9, "components": 19, "iterations": [15, 33],
                             "time_per_trial_ms": [47.17, 0.55], "kinematically_feasible": 98}},
    }


def test_the_status_pages_say_what_the_metrics_say(tmp_path):
    metrics = _fixture_metrics()
    block = status_block(metrics)
    assert "Test CPU, 2 cores, 23.5 GiB" in block and "mujoco 4.1.0" in block
    assert "The run took 2 min 06 s" in block
    assert "30/40 trials feasible (75.0 %; paper 2674/3185 = 84.0 %)" in block
    assert "K = 3 by the standard BIC" in block and "| synthesized, refined to contact | 88 % | 62 % |" in block
    assert "**1/2 held with the synergy-space control, 0/2 closing straight" in block
    assert "12.3 mm mean by motor CLIK" in block
    steps = benchmarks_block(metrics)
    assert "| paper 1: map | 65 s |" in steps and "| **total** | **2 min 06 s** |" in steps
    other = json.loads(json.dumps(metrics))
    other["environment"]["packages"]["mujoco"] = "4.0.1"
    other["paper1"]["experiment"]["grasps"][1]["success"] = True
    compared = benchmarks_block(metrics, other)
    assert "| result | mujoco 4.1.0 | mujoco 4.0.1 |" in compared
    assert "| paper 1: held with / without correction | 1/2 / 0/2 | 2/2 / 0/2 |" in compared
    readme = readme_block(metrics)
    assert "took 2.1 min." in readme and "1/2 grasps held" in readme and "30/40 generated grasps feasible" in readme
    seeded = json.loads(json.dumps(metrics))  # a second demonstration seed, run after the demo's own 30 s of steps
    seeded["step_seconds"]["paper 1: seed 3"] = 30.0
    seeded["paper1"]["seeds"] = [{"seed": 0, "success": [True, False], "success_without_correction": [False, False]},
                                 {"seed": 3, "success": [True, True], "success_without_correction": [False, True],
                                  "seconds": 30.0}]
    assert "took 2.1 min (and 0.5 min more for demonstration seeds 3)." in readme_block(seeded)
    # the script writes the blocks, keeps the metrics, and --check then passes; a changed number makes it fail
    (tmp_path / "docs").mkdir()
    for name, (relative, _) in BLOCKS.items():
        (tmp_path / relative).write_text(f"# hand-written\n<!-- numbers:{name}:begin -->\nold\n"
                                         f"<!-- numbers:{name}:end -->\nprose\n")
    run = tmp_path / "metrics.json"
    run.write_text(json.dumps(metrics))
    assert main([str(run), "--root", str(tmp_path)]) == 0
    kept = tmp_path / "docs" / "metrics.json"
    assert json.loads(kept.read_text()) == metrics
    status = (tmp_path / "docs" / "status.md").read_text()
    assert status.startswith("# hand-written\n") and status.endswith("prose\n") and block in status
    assert main([str(kept), "--root", str(tmp_path), "--check"]) == 0
    metrics["paper2"]["generation"]["feasible"] = 31
    kept.write_text(json.dumps(metrics))
    assert main([str(kept), "--root", str(tmp_path), "--check"]) == 1


def test_a_file_without_its_markers_or_a_wrong_metrics_file_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(FileFormatError, match="no <!-- numbers:status:begin -->"):
        replace_block("no markers here", "status", "x")
    bad = tmp_path / "metrics.json"
    bad.write_text("[1, 2]")
    assert main([str(bad), "--root", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip().endswith("not a synergrasp demo metrics.json")
