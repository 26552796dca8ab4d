"""Paper 1's pipeline ("Learning Grasps in a Synergy-based Framework") on the built-in defaults, SCHUNK SVH on the
KUKA LWR 4+: demonstrate (synthetic human demonstrations) -> map (CLIK onto the hand and the arm, hand and arm
synergies) -> networks (the hand and arm ensembles, as ``synergrasp mnn train``) -> experiment (the 10 reach-to-grasps
in MuJoCo with and without the synergy-space correction) -> figures and the comparison with the paper's numbers.

Every step writes its file in the run folder (``demonstrations/``, ``robot_grasps.h5``, ``mnn.h5``,
``experiment.json``) and is skipped when that file is there, complete and made with the same settings and code
(:mod:`synergrasp.pipeline.ledger`).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from synergrasp.atomic import atomic_open
from synergrasp.demonstration.synthetic import demonstration_plan, synthesize_demonstrations
from synergrasp.ensemble import PAPER_RATIO, GraspNetworks, NetworkEvaluation, evaluate_grasp_networks
from synergrasp.ensemble.files import read_mnn, write_mnn
from synergrasp.ensemble.grasp_networks import HELD_OUT_FRACTION, HandCoupling, train_grasp_networks
from synergrasp.errors import FileFormatError
from synergrasp.experiment.paper1 import PAPER1_GRASPS, ExperimentGrasp, ExperimentResult, run_experiment
from synergrasp.experiment.reach import ReachOptions, reach_scene, run_reach
from synergrasp.io.demonstration import read_hand_recording
from synergrasp.io.robot_grasps import RobotGrasps, read_robot_grasps, write_robot_grasps
from synergrasp.demonstration.folder import HAND_FILE
from synergrasp.mapping.demonstrations import map_demonstrations
from synergrasp.pipeline.foundation import draw_once
from synergrasp.pipeline.ledger import Ledger, step_key
from synergrasp.progress import Console
from synergrasp.report.html import Section, Table
from synergrasp.report.paper1_figures import mapping_error_figure, network_mse_figure
from synergrasp.report.status import count_spread
from synergrasp.robots import load_robot

PAPER = {
    "demonstrations": 38,
    "hand_synergies": 3,
    "arm_synergies": {"position": 1, "orientation": 1},
    "networks": 50,
    "hidden": [10, 10],
    "activation": "sigmoid",
    "best_network_to_ensemble_mse": PAPER_RATIO,
    "grasps": 10,
}
"""Paper 1's reported numbers (sections 2-4); the ensemble's MSE is "at least an order of magnitude" below every
network's."""

RENDERS = (
    ("paper1_fig4_precision_grasp.png", "Fig. 4: a precision grasp", lambda spec, grasp: grasp == "precision"),
    ("paper1_fig5_cylinder_power_grasp.png", "Fig. 5: a cylindrical power grasp",
     lambda spec, grasp: spec.startswith("cylinder") and grasp == "power"),
    ("paper1_fig6_sphere_grasp.png", "Fig. 6: a sphere grasp", lambda spec, grasp: spec.startswith("sphere")),
)
"""The experiment's renders like the paper's figs. 4-6: (file, caption, which grasp): each shows the first grasp of
the list that fits (one not shown already), at the end of its hold with the synergy-space correction."""

_ARM_MEASURES = (("palm_position_error", "palm position", "mm"), ("palm_orientation_error", "palm orientation", "deg"),
                 ("elbow_error", "elbow position", "mm"), ("swivel_error", "swivel angle", "deg"),
                 ("elbow_flexion_error", "elbow flexion", "deg"))
_SCALE = {"mm": 1000.0, "deg": float(np.rad2deg(1.0))}  # from [m] and [rad]


@dataclass(frozen=True)
class Paper1Settings:
    """What the paper-1 run does. Defaults: the paper's protocol.

    Attributes:
        subjects: synthetic demonstrators; seed: seed of the demonstrations, of the held-out choice and training.
        demonstrations: keep only the first ones of the demonstration plan (None: all 50).
        networks: networks per ensemble (paper: 50).
        held_out: share of each family's objects kept out of training (as ``synergrasp mnn train``).
        grasps: the experiment's (object spec, grasp type) pairs (paper: 5 cylinders and 5 spheres).
        reach: how each reach-to-grasp runs.
        workers: processes the grasp placement and the experiment's runs are spread over (None: all cores).
        further_seeds: more demonstration seeds, each run through the whole pipeline again (in
            ``OUT/seeds/seed<N>``, its own files, figures and ledger); the experiment's results of every seed and
            their spread go beside this run's in the metrics and the report.
    """

    subjects: int = 5
    seed: int = 0
    demonstrations: int | None = None
    networks: int = 50
    held_out: float = HELD_OUT_FRACTION
    grasps: tuple[tuple[str, str], ...] = PAPER1_GRASPS
    reach: ReachOptions = field(default_factory=ReachOptions)
    workers: int | None = None
    further_seeds: tuple[int, ...] = ()


def _demonstrate(folder: Path, s: Paper1Settings, log: Console, ledger: Ledger, key: str) -> tuple[str, ...]:
    """The demonstrations' object specs, after writing the demonstrations unless they are there, complete and made
    with ``key``."""
    path = folder / HAND_FILE
    expected = s.demonstrations or len(demonstration_plan(s.subjects, s.seed))
    if ledger.fresh(path, key):
        try:
            recording = read_hand_recording(path)
            if len(recording) == expected and all((folder / name).is_file() for name in recording.arm_recording):
                log(f"demonstrate: {path} and its {len(recording)} MVNX files exist, kept")
                return recording.object_spec
        except FileFormatError:
            pass
    log(f"demonstrate: {expected} synthetic demonstrations by {s.subjects} subjects into {folder}")
    specs = synthesize_demonstrations(folder, s.subjects, s.seed, s.demonstrations)[1].object_spec
    ledger.record(path, key)
    return specs


def _map(path: Path, folder: Path, specs: tuple[str, ...], workers: int | None, log: Console, ledger: Ledger,
         key: str) -> RobotGrasps:
    """The robot grasp database of the demonstrations in ``folder`` (``specs``: their objects, in order)."""
    if ledger.fresh(path, key):
        try:
            grasps = read_robot_grasps(path)
            if tuple(grasps.columns["object_spec"]) == tuple(specs):
                log(f"map: {path} exists, kept")
                return grasps
        except FileFormatError:
            pass
    log("map: fingertips onto the SVH (motor CLIK), grasps placed on their objects and tested in MuJoCo, synergies, "
        "synergy CLIK; reaches onto the LWR (direct and human-like)")
    with log.progress("placements", len(specs)) as bar:
        grasps = map_demonstrations(folder, workers=workers, progress=bar)
    write_robot_grasps(path, grasps)
    ledger.record(path, key)
    return grasps


def _networks(path: Path, grasps: RobotGrasps, s: Paper1Settings, log: Console, ledger: Ledger,
              key: str) -> GraspNetworks:
    if ledger.fresh(path, key):
        try:
            networks = read_mnn(path)
            log(f"networks: {path} exists, kept")
            return networks
        except FileFormatError:
            pass
    log(f"networks: {s.networks} hand and {s.networks} arm networks on the {len(grasps.held())} mapped grasps that "
        "hold in physics")
    coupling = HandCoupling.from_robot(load_robot(str(grasps.attrs.get("hand", "schunk_svh"))))
    networks = train_grasp_networks(grasps, coupling, s.networks,
                                    held_out_fraction=s.held_out, random_state=s.seed)
    write_mnn(path, networks)
    ledger.record(path, key)
    return networks


def _read_experiment(path: Path, grasps: tuple[tuple[str, str], ...]) -> tuple[ExperimentResult, float | None] | None:
    """The experiment file at ``path`` if it exists, is valid and holds ``grasps`` in that order; else None."""
    try:
        data = json.loads(path.read_text())
        records = tuple(ExperimentGrasp(**{f.name: row[f.name] for f in fields(ExperimentGrasp)})
                        for row in data["grasps"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if [(g.object, g.grasp) for g in records] != [tuple(g) for g in grasps]:
        return None
    return ExperimentResult(records), data.get("wall_time_s")


def _render_choice(grasps: tuple[tuple[str, str], ...], figures: Path, hold_time: float) -> dict[int, tuple[Path, str]]:
    """Grasp index -> (PNG path, caption) of the renders like the paper's figs. 4-6 (see ``RENDERS``) at the end of
    the hold of ``hold_time`` [s]."""
    chosen: dict[int, tuple[Path, str]] = {}
    for name, caption, fits in RENDERS:
        index = next((k for k, (spec, grasp) in enumerate(grasps) if k not in chosen and fits(spec, grasp)), None)
        if index is not None:
            chosen[index] = (figures / name, f"{caption}: {grasps[index][1]} grasp of {grasps[index][0]}, "
                                             f"at the end of the {hold_time:g} s hold")
    return chosen


def _experiment(path: Path, networks: GraspNetworks, grasps: RobotGrasps, renders: dict[int, tuple[Path, str]],
                s: Paper1Settings, log: Console, ledger: Ledger, key: str) -> tuple[ExperimentResult, float | None]:
    kept = _read_experiment(path, s.grasps) if ledger.fresh(path, key) else None
    if kept is not None:
        log(f"experiment: {path} exists, kept")
        for index, (png, _) in renders.items():
            if not ledger.fresh(png, key):
                spec, grasp = s.grasps[index]
                log(f"  render {png.name}")
                run_reach(reach_scene(spec, s.reach), networks, spec, grasp, options=s.reach, render=png)
                ledger.record(png, key)
        return kept
    log(f"experiment: {len(s.grasps)} reach-to-grasps with and without correction in MuJoCo")
    start = time.perf_counter()
    with log.progress("runs", 2 * len(s.grasps)) as bar:
        result = run_experiment(networks, s.grasps, database_specs=list(grasps.columns["object_spec"]),
                                options=s.reach, progress=bar, workers=s.workers,
                                renders={index: png for index, (png, _) in renders.items()})
    wall = time.perf_counter() - start
    with atomic_open(path, "w") as handle:
        json.dump({**result.to_dict(), "wall_time_s": wall}, handle, indent=2)
    for png, _ in renders.values():
        ledger.record(png, key)
    ledger.record(path, key)
    return result, wall


def _summary(values: np.ndarray) -> dict:
    values = np.asarray(values, dtype=np.float64)
    return {"mean": float(values.mean()), "max": float(values.max())}


def _mapping_metrics(grasps: RobotGrasps) -> dict:
    """What the mapping did: fingertip errors [m], arm errors [m] / [rad], synergy variances and reconstruction."""
    c, a = grasps.columns, grasps.attrs
    return {
        "fingertip_error_m": {"motor_clik": _summary(c["fingertip_error"]),
                              "synergy_clik": _summary(c["synergy_fingertip_error"])},
        "arm": {method: {measure: _summary(c[f"{measure}_{method}"]) for measure, _, _ in _ARM_MEASURES}
                for method in ("direct", "human_like")},
        "arm_target_reachable": int(np.sum(c["arm_target_reachable"])),
        "placed_holding": int(np.sum(c["physics_hold"])),
        "hand_synergy_variance_ratio": [float(v) for v in a["hand_synergy_explained_variance_ratio"]],
        "arm_synergy_variance_ratio": {part: float(np.asarray(a[f"arm_synergy_{part}_variance_ratio"])[0])
                                       for part in ("position", "orientation")},
        "arm_synergy_reconstruction": {"position_m": _summary(c["arm_synergy_position_error"]),
                                       "orientation_rad": _summary(c["arm_synergy_orientation_error"])},
    }


def _network_metrics(networks: GraspNetworks, evaluation: NetworkEvaluation) -> dict:
    metrics: dict = {"networks": networks.hand.n_networks, "hidden": list(networks.hand.hidden),
                     "activation": networks.hand.activation, "held_out_rows": evaluation.n_rows,
                     "held_out_objects": list(evaluation.objects), "training_objects": len(networks.training_objects)}
    for part in ("hand", "arm"):
        metrics[part] = {"mse_individual": [float(v) for v in getattr(evaluation, f"mse_individual_{part}")],
                         "mse_ensemble": float(getattr(evaluation, f"mse_ensemble_{part}")),
                         "ratio_best_network_to_ensemble": getattr(evaluation, f"ratio_{part}")}
    return metrics


def _families(specs: tuple[str, ...]) -> dict[str, int]:
    families = [spec.partition(":")[0] for spec in specs]
    return {family: families.count(family) for family in sorted(set(families))}


def _lift_and_hold(reach: ReachOptions) -> str:
    return f"lift {100 * reach.plan.lift:g} cm, hold {reach.hold_time:g} s"


def _comparison(metrics: dict, experiment: ExperimentResult, reach: ReachOptions) -> list[list[object]]:
    """Rows of (quantity, paper, ours, note)."""
    d, m, n = metrics["demonstrations"], metrics["mapping"], metrics["networks"]
    hand_variance = sum(m["hand_synergy_variance_ratio"][:PAPER["hand_synergies"]])
    arm_variance = m["arm_synergy_variance_ratio"]
    grasp_families = _families(tuple(g.object for g in experiment.grasps))
    widths = str(n["hidden"][0]) if len(set(n["hidden"])) == 1 else "/".join(map(str, n["hidden"]))
    return [
        ["arm demonstrations", str(PAPER["demonstrations"]),
         f"{d['count']} ({', '.join(f'{v} {k}' for k, v in d['families'].items())}; {d['subjects']} subjects)",
         "ours: synthetic demonstrator (human hand model + MVNX arm reaches); the paper's recordings are not public"],
        ["hand synergies (SVH motors)", str(PAPER["hand_synergies"]),
         f"{len(m['hand_synergy_variance_ratio'])} ({hand_variance:.1%} of the motor variance)",
         f"PCA of the motors of the {m['placed_holding']} of {d['count']} mapped grasps that lift their object once "
         "placed on it in MuJoCo"],
        ["arm Cartesian synergies", "1 position + 1 orientation",
         f"1 + 1 ({arm_variance['position']:.1%} and {arm_variance['orientation']:.1%} of the variance)",
         "first principal component of the palm positions and of the quaternion vector parts, object frame"],
        ["networks per ensemble", f"{PAPER['networks']}, 2 hidden layers x 10 sigmoid neurons",
         f"{n['networks']}, {len(n['hidden'])} hidden layers x {widths} {n['activation']} neurons",
         "Levenberg-Marquardt as Matlab's fitnet (random 70/15/15 division, validation stop)"],
        ["best network MSE / ensemble MSE", f">= {PAPER['best_network_to_ensemble_mse']:g} (\"at least an order of "
         "magnitude\")", f"hand {n['hand']['ratio_best_network_to_ensemble']:.3g}, "
         f"arm {n['arm']['ratio_best_network_to_ensemble']:.3g}",
         f"on {n['held_out_rows']} held-out grasps of {len(n['held_out_objects'])} objects never trained on"],
        ["grasps in the experiment", f"{PAPER['grasps']} (5 cylinders, 5 spheres)",
         f"{len(experiment.grasps)} ({', '.join(f'{v} {k}' for k, v in grasp_families.items())})",
         "power and precision grasps, seen and unseen objects"],
        [f"grasps held ({_lift_and_hold(reach)})", "not given (\"some of the results are shown\")",
         f"{experiment.success_rate:.0%} with correction, {experiment.success_rate_without_correction:.0%} without",
         "MuJoCo; success: the object rose with the palm and left the table"],
    ]


def _mapping_rows(m: dict) -> list[list[object]]:
    """Rows of (quantity, mean, max) with units in the quantity."""
    def row(label: str, summary: dict, unit: str) -> list[object]:
        return [f"{label} [{unit}]", f"{_SCALE[unit] * summary['mean']:.2f}", f"{_SCALE[unit] * summary['max']:.2f}"]

    rows = [row("fingertip distance, motor CLIK", m["fingertip_error_m"]["motor_clik"], "mm"),
            row("fingertip distance, synergy CLIK (3 synergies)", m["fingertip_error_m"]["synergy_clik"], "mm")]
    for method, label in (("direct", "direct"), ("human_like", "human-like")):
        rows += [row(f"arm {label}: {name}", m["arm"][method][measure], unit) for measure, name, unit in _ARM_MEASURES]
    rows += [row("arm synergy reconstruction: palm position", m["arm_synergy_reconstruction"]["position_m"], "mm"),
             row("arm synergy reconstruction: palm orientation", m["arm_synergy_reconstruction"]["orientation_rad"],
                 "deg")]
    return rows


def _figures(figures: Path, grasps: RobotGrasps, evaluation: NetworkEvaluation, log: Console, ledger: Ledger,
             key: str) -> list[tuple[Path, str, int]]:
    """The network figure (paper 1, fig. 3) and the mapping errors; each drawn unless the ledger has it made with
    ``key`` (the networks' key)."""
    made = []
    for name, caption, width, draw in (
        ("paper1_fig3_networks.png", "Fig. 3: each network's MSE on the held-out objects and the averaged output's, "
         "hand (left) and arm (right)", 1000, lambda: network_mse_figure(evaluation)),
        ("paper1_mapping_errors.png", "Mapping errors per demonstration: fingertips (motor and synergy CLIK) and the "
         "arm's elbow and swivel (direct and human-like mapping)", 1000, lambda: mapping_error_figure(grasps.columns)),
    ):
        made.append((draw_once(figures / name, draw, log, ledger, key), caption, width))
    return made


def run_paper1(out: Path, figures: Path, settings: Paper1Settings, log: Console,
               ledger: Ledger | None = None) -> tuple[dict, list[Section]]:
    """Run paper 1's pipeline into ``out`` (figures into ``figures``); return its metrics and report sections.
    ``ledger``: the keys of the files already in ``out`` (default: ``out``'s own)."""
    s = settings
    ledger = ledger or Ledger(out)
    folder = out / "demonstrations"
    demonstrated = step_key("demonstrate", {"subjects": s.subjects, "seed": s.seed, "count": s.demonstrations})
    mapped = step_key("map", {}, demonstrated)
    trained = step_key("networks", {"networks": s.networks, "held_out": s.held_out, "seed": s.seed}, mapped)
    tested = step_key("experiment", {"grasps": s.grasps, "reach": s.reach}, trained)
    with log.step("paper 1: demonstrate"):
        specs = _demonstrate(folder, s, log, ledger, demonstrated)
    with log.step("paper 1: map"):
        grasps = _map(out / "robot_grasps.h5", folder, specs, s.workers, log, ledger, mapped)
    with log.step("paper 1: networks"):
        networks = _networks(out / "mnn.h5", grasps, s, log, ledger, trained)
        evaluation = evaluate_grasp_networks(networks)
    renders = _render_choice(s.grasps, figures, s.reach.hold_time)
    with log.step("paper 1: experiment"):
        experiment, experiment_time = _experiment(out / "experiment.json", networks, grasps, renders, s, log, ledger,
                                                  tested)
    with log.step("paper 1: figures"):
        log("figures: paper 1's figure 3 and the mapping errors")
        made = _figures(figures, grasps, evaluation, log, ledger, trained)
    made += [(png, caption, 480) for png, caption in renders.values()]

    metrics = {
        "demonstrations": {"count": len(grasps), "subjects": int(len(np.unique(grasps.columns["subject"]))),
                           "families": _families(specs)},
        "mapping": _mapping_metrics(grasps),
        "networks": _network_metrics(networks, evaluation),
        "experiment": experiment.to_dict(),
        "experiment_wall_time_s": experiment_time,
        "paper": PAPER,
    }
    seed_runs = _further_seeds(out, s, log)
    if seed_runs:
        metrics["seeds"] = [_seed_outcome(s.seed, metrics["experiment"]), *seed_runs]
    experiment_rows = [
        [g.object, g.grasp, "yes" if g.seen_in_training else "no", f"{1000 * g.palm_error_m:.1f}",
         f"{np.rad2deg(g.palm_error_rad):.2f}", "yes" if g.success else "no",
         "yes" if g.success_without_correction else "no", f"{round(1000 * g.object_rise):d}"]
        for g in experiment.grasps
    ]
    network_rows = []
    for part in ("hand", "arm"):
        individual = np.array(metrics["networks"][part]["mse_individual"])
        network_rows.append([part, f"{individual.min():.3g}", f"{individual.mean():.3g}", f"{individual.max():.3g}",
                             f"{metrics['networks'][part]['mse_ensemble']:.3g}",
                             f"{metrics['networks'][part]['ratio_best_network_to_ensemble']:.3g}"])
    sections = [
        Section(
            "Paper 1: Learning Grasps in a Synergy-based Framework (SCHUNK SVH on the KUKA LWR 4+)",
            ["Human demonstrations (fingertips and palm pose of each grasp, the arm's reach in MVNX) are mapped onto "
             "the SVH by CLIK on the fingertips, the SVH motor postures give 3 synergies by PCA, and the palm poses "
             "1 position and 1 orientation Cartesian synergy; the reaches are mapped onto the LWR directly (palm pose) "
             "and human-like (elbow and swivel kept). Two ensembles of networks map an object's size and grasp type to "
             "the hand and the arm synergy coefficients; the averaged output drives the reach-to-grasp. Our numbers "
             "beside the paper's:"],
            tables=[(["quantity", "paper", "ours", "note"], _comparison(metrics, experiment, s.reach))],
        ),
        Section(
            "Paper 1: mapping, networks and the experiment",
            ["Mapping errors per demonstration (mean and worst). The networks' MSE is in the outputs' units squared "
             "(hand: synergy coefficients [rad^2]; arm: alpha_p [m^2] and alpha_eps), on the held-out objects. "
             "Experiment: the arm reaches the networks' palm pose along a straight quintic path, approaches until the "
             "hand touches the object and closes it, with the synergy-space control and its motor effort thresholds "
             f"(correction) or straight to the networks' target (without); then the test: {_lift_and_hold(s.reach)}."],
            tables=[
                Table(["quantity", "mean", "max"], _mapping_rows(metrics["mapping"]),
                      f"Mapping errors over the {metrics['demonstrations']['count']} demonstrations."),
                Table(["ensemble", "best network", "mean network", "worst network", "averaged output",
                       "best / averaged [-]"], network_rows,
                      f"Held-out MSE of the {metrics['networks']['networks']} networks of each ensemble and of their "
                      "averaged output: hand in [rad^2] (3 synergy coefficients), arm in alpha_p [m^2] and alpha_eps "
                      f"[-] (mixed); {metrics['networks']['held_out_rows']} held-out grasps."),
                Table(["object", "grasp", "seen in training", "palm error [mm]", "palm error [deg]", "held",
                       "held without correction", "object rise [mm]"], experiment_rows,
                      f"The {len(experiment.grasps)} reach-to-grasps. Palm error: the palm's pose when the hand "
                      "closes against the networks' planned pose. Object rise: the object's height at the end of "
                      "the hold over its start, with the correction; it is negative when the object fell off the "
                      "table."),
            ],
            figures=made,
        ),
    ]
    if seed_runs:
        sections[-1].tables.append(_seed_table(metrics["seeds"]))
    return metrics, sections


def _seed_outcome(seed: int, experiment: dict) -> dict:
    """One seed's experiment outcome: its success rates and each grasp's success, with and without correction."""
    grasps = experiment["grasps"]
    return {"seed": seed, "success_rate": experiment["success_rate"],
            "success_rate_without_correction": experiment["success_rate_without_correction"],
            "success": [g["success"] for g in grasps],
            "success_without_correction": [g["success_without_correction"] for g in grasps]}


def _further_seeds(out: Path, s: Paper1Settings, log: Console) -> list[dict]:
    """The experiment's outcome of each of ``s.further_seeds`` (:func:`_seed_outcome`), each seed's pipeline run
    into ``out/seeds/seed<N>`` (kept steps kept, as any run's); their steps are timed as one step per seed, whose
    wall time [s] the outcome keeps as ``seconds``."""
    outcomes = []
    for seed in dict.fromkeys(n for n in s.further_seeds if n != s.seed):
        folder = out / "seeds" / f"seed{seed}"
        (folder / "figures").mkdir(parents=True, exist_ok=True)
        with log.step(f"paper 1: seed {seed}"):
            log(f"seed {seed}: the pipeline with demonstration seed {seed} into {folder}")
            sub = Console(write=log, quiet=log.quiet)  # its lines go through, its steps are not this run's
            seed_metrics, _ = run_paper1(folder, folder / "figures", replace(s, seed=seed, further_seeds=()), sub)
        outcomes.append({**_seed_outcome(seed, seed_metrics["experiment"]), "seconds": log.steps[-1][1]})
    return outcomes


def _seed_table(outcomes: list[dict]) -> Table:
    """The experiment per demonstration seed, and the spread over the seeds."""
    def held(outcome: dict, key: str) -> str:
        return f"{sum(outcome[key])}/{len(outcome[key])}"

    rows = [[o["seed"], held(o, "success"), held(o, "success_without_correction"),
             " ".join("+" if ok else "-" for ok in o["success"])] for o in outcomes]
    spread = [count_spread([sum(o[key]) for o in outcomes]) for key in ("success", "success_without_correction")]
    rows.append(["spread", *spread, ""])
    return Table(["demonstration seed", "held with correction", "held without correction",
                  "each grasp (with correction, in the table's order)"], rows,
                 f"The experiment over {len(outcomes)} demonstration seeds: each seed's demonstrations, mapping, "
                 "networks and reaches made anew (the first row is the run above); the spread is the mean and the "
                 "range of the held counts.")
