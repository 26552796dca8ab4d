"""Paper 2's pipeline ("Synergy-level Grasp Synthesis Learning") on the built-in default, Barrett hand + spray flask:
generate -> learn (synergy GMM, and the GMM + GMR baseline) -> synthesize -> evaluate -> validate in physics ->
figures 1-6 and the comparison with the paper's numbers.

Every step writes its file in the run folder and is skipped when that file is there, complete and made with the same
settings and code (:mod:`synergrasp.pipeline.ledger`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from synergrasp.errors import FileFormatError
from synergrasp.generate import generate_grasps
from synergrasp.generate.engine import DEFAULT_RESTARTS
from synergrasp.grasp.contacts import Tolerances
from synergrasp.grasp.record import POSTURE_COLUMNS, GraspSet
from synergrasp.graspable.files import model_from_data, model_to_data
from synergrasp.graspable.learning import learn_grasp_model, learn_summary
from synergrasp.graspable.model import GMR_METHOD
from synergrasp.graspable.paper import DEFAULT_COMPONENT_RANGE, PAPER_START_RADIUS, PAPER_TRIALS
from synergrasp.graspable.projection import position_projection
from synergrasp.graspable.synthesis_run import object_center, synthesize_grasps
from synergrasp.graspable.tables import generation_table, synthesis_table
from synergrasp.io import GraspWriter, read_grasps, read_model, write_grasps, write_model
from synergrasp.objects import get_object
from synergrasp.pipeline.foundation import draw_once
from synergrasp.pipeline.ledger import Ledger, step_key
from synergrasp.progress import Console
from synergrasp.report import figures as fig
from synergrasp.report.html import Section, Table
from synergrasp.robots import load_robot
from synergrasp.sim.render import render_grasp_grid
from synergrasp.sim.options import ValidationOptions
from synergrasp.sim.validate import validate_grasp_sets


PAPER = {
    "feasible": (2674, 3185),
    "synergy_variance": 0.90,
    "components": 19,
    "iterations": (15, 33),
    "time_per_trial_ms": (47.17, 0.55),
    "kinematically_feasible": 98,
    "distance_init_final_m": (0.2697, 0.0260),
    "distance_init_nearest_center_m": (0.4061, 0.0838),
    "gmr_time_ms": 10.0,
}
"""Paper 2's reported numbers (section V)."""
PHYSICS = "physics"
"""The ledger part of the physics verdicts added to a grasp file."""


@dataclass(frozen=True)
class Paper2Settings:
    """What the paper-2 run does. Defaults: the paper's protocol.

    Attributes:
        hand, object: built-in names (or an MJCF path / object spec).
        positions, orientations: generation trials (paper: 5 x 637).
        trials, radius: synthesis protocol (paper: 100 starts uniform in a 0.4 m ball) [m].
        seed: seed of generation jitter, learning and synthesis starts.
        validate_generated: how many feasible generated grasps (a random subset) are tested in physics.
        component_range: the numbers of Gaussians the BIC sweep tries (paper: up to about 30).
        workers: processes for generation, learning, refinement and physics (None: all cores).
    """

    hand: str = "barrett"
    object: str = "spray_flask"
    positions: int = 5
    orientations: int = 637
    trials: int = PAPER_TRIALS
    radius: float = PAPER_START_RADIUS
    seed: int = 0
    validate_generated: int = 300
    component_range: tuple[int, int] = DEFAULT_COMPONENT_RANGE
    workers: int | None = None


def _complete(path: Path) -> GraspSet | None:
    """The grasp file at ``path`` if it exists, is valid and was finished; else None."""
    if not path.exists():
        return None
    try:
        grasps = read_grasps(path)
    except FileFormatError:
        return None
    return grasps if bool(grasps.attrs.get("complete", True)) and not grasps.attrs.get("interrupted", False) else None


def _generate(out: Path, s: Paper2Settings, hand, obj, log: Console, ledger: Ledger,
              key: str) -> tuple[GraspSet, float | None]:
    path = out / "grasps.h5"
    grasps = _complete(path) if ledger.fresh(path, key) else None
    if grasps is not None:
        log(f"generate: {path} is complete, kept")
        return grasps, grasps.attrs.get("wall_time_s")
    log(f"generate: {s.positions} x {s.orientations} optimization trials of {s.hand} on {s.object}")
    writer: GraspWriter | None = None

    def checkpoint(chunk: GraspSet) -> None:
        nonlocal writer
        if writer is None:
            writer = GraspWriter(path, hand=chunk.hand, object=chunk.object, joint_names=chunk.joint_names,
                                 attrs=chunk.attrs, checkpoint_interval=10.0)
        writer.append(chunk)

    start = time.perf_counter()
    with log.progress("trials", s.positions * s.orientations) as bar:
        grasps = generate_grasps(hand, obj, positions=s.positions, orientations=s.orientations, seed=s.seed,
                                 workers=s.workers, progress=bar, checkpoint=checkpoint, hand_name=s.hand,
                                 object_name=s.object)
    wall = time.perf_counter() - start
    interrupted = bool(grasps.attrs.get("interrupted", False))
    write_grasps(path, grasps, {"complete": not interrupted, "wall_time_s": wall})
    if interrupted:
        raise KeyboardInterrupt
    ledger.record(path, key)
    return grasps, wall


def _learn(path: Path, grasps: GraspSet, log: Console, ledger: Ledger, key: str, **options: Any):
    if ledger.fresh(path, key):
        try:
            model = model_from_data(read_model(path))
            log(f"learn: {path} exists, kept")
            return model
        except FileFormatError:
            pass
    log(f"learn: {options.get('method', 'synergy')} model from {int(grasps.feasible.sum())} feasible grasps")
    with log.progress("mixtures fitted") as bar:
        model = learn_grasp_model(grasps, progress=bar, **options)
    write_model(path, model_to_data(model, hand=grasps.hand, object=grasps.object, joint_names=grasps.joint_names))
    ledger.record(path, key)
    return model


def _synthesize(path: Path, model, hand, obj, s: Paper2Settings, log: Console, ledger: Ledger, key: str, *,
                paths: bool, refine_options: dict | None = None) -> GraspSet:
    """Synthesize the protocol's trials and refine each preshape into a grasp in contact (preshapes kept)."""
    grasps = _complete(path) if ledger.fresh(path, key) else None
    if grasps is not None and (not paths or "path_position" in grasps.extra):
        log(f"synthesize: {path} exists, kept")
        return grasps
    log(f"synthesize: {s.trials} trials, starts in a {s.radius} m ball, preshapes refined into grasps ({path.name})")
    with log.progress("preshapes refined", s.trials) as bar:
        run = synthesize_grasps(model, hand, obj, hand_name=s.hand, object_name=s.object, n_trials=s.trials,
                                radius=s.radius, seed=s.seed, record_path=paths, refine=True,
                                refine_options={**(refine_options or {}), "workers": s.workers, "progress": bar})
    write_grasps(path, run.grasps)
    ledger.record(path, key)
    return run.grasps


def _preshapes(grasps: GraspSet) -> GraspSet:
    """The synthesized preshapes of a refined set, as a grasp set of their own (for their physics test; without the
    refined grasps' pregrasp and squeeze postures)."""
    return replace(grasps, position=grasps.extra["preshape_position"], rotation=grasps.extra["preshape_rotation"],
                   joints=grasps.extra["preshape_joints"], success=None, **dict.fromkeys(POSTURE_COLUMNS))


def _physics(out: Path, grasps: GraspSet, synth: GraspSet, gmr_synth: GraspSet, hand, obj, s: Paper2Settings,
             log: Console, ledger: Ledger, key: str) -> tuple[GraspSet, GraspSet, GraspSet, dict[str, float]]:
    """Physics verdicts, in one run of the worker processes, of the refined synthesized and GMR grasps (written into
    their files), of a random subset of the feasible generated grasps (``grasps_physics.h5``) and of both kinds of
    preshapes as synthesized (their rates only). Sets whose file already has its verdicts, made with ``key``, are
    kept."""
    physics_path = out / "grasps_physics.h5"
    physics = _complete(physics_path) if ledger.fresh(physics_path, key, PHYSICS) else None
    if physics is None or physics.success is None:
        rng = np.random.default_rng(s.seed)
        feasible = np.flatnonzero(grasps.feasible)
        chosen = np.sort(rng.choice(feasible, size=min(s.validate_generated, feasible.size), replace=False))
        physics = replace(grasps.select(chosen), success=None)
    files = {"synth": (out / "synth.h5", synth), "gmr_synth": (out / "gmr_synth.h5", gmr_synth),
             "generated": (physics_path, physics)}
    pending = {name: rows for name, (path, rows) in files.items()
               if rows.success is None or not ledger.fresh(path, key, PHYSICS)}
    tested = {**pending, "synthesized_preshapes": _preshapes(synth), "gmr_preshapes": _preshapes(gmr_synth)}
    total = sum(map(len, tested.values()))
    log(f"validate: {total} grasps in MuJoCo (close, then gravity in 6 directions): "
        + ", ".join(f"{len(g)} {name.replace('_', ' ')}" for name, g in tested.items()))
    with log.progress("grasps", total) as bar:
        results = validate_grasp_sets(list(tested.values()), hand, obj, workers=s.workers, progress=bar)
    validated = {name: result[0] for name, result in zip(tested, results)}
    for name in pending:
        write_grasps(files[name][0], validated[name])
        ledger.record(files[name][0], key, PHYSICS)
    kept = {name: validated.get(name, rows) for name, (_, rows) in files.items()}
    raw = {name: _rate(validated[name]) for name in ("synthesized_preshapes", "gmr_preshapes")}
    return kept["synth"], kept["gmr_synth"], kept["generated"], raw


def _rate(grasps: GraspSet) -> float:
    return float(np.mean(grasps.success)) if len(grasps) else float("nan")


def _figures(figures: Path, hand, obj, grasps: GraspSet, model, synth: GraspSet, physics: GraspSet,
             s: Paper2Settings, log: Console, ledger: Ledger, key: str) -> list[tuple[Path, str, int]]:
    """Paper 2's figures 1-6 and a physics grid; each is drawn unless the ledger has it made with ``key`` (the
    physics step's, which follows every other)."""
    feasible = grasps.select(grasps.feasible)
    surface = obj.sample_surface(3000, seed=0).points
    c = object_center(obj)
    bounds = np.array([[c[0] - s.radius, c[0] + s.radius], [c[2] - s.radius, c[2] + s.radius]])
    made: list[tuple[Path, str, int]] = []

    def figure(name: str, caption: str, width: int, draw: Callable[[], object]) -> None:
        made.append((draw_once(figures / name, draw, log, ledger, key), caption, width))

    projection = None

    def project():
        nonlocal projection
        if projection is None:
            projection = position_projection(model, ("x", "z"), bounds=bounds, training_position=feasible.position)
        return projection

    figure("fig1_grasps.png", "Fig. 1: feasible generated grasps of the Barrett hand on the spray flask", 1000,
           lambda: fig.grasp_grid_figure(hand, obj, feasible, range(8)))
    figure("fig2_synergies.png", "Fig. 2: the first three synergies, q_mean + lambda e_j for lambda = -1, 0, 1", 1000,
           lambda: fig.synergy_figure(hand, model.synergies_))
    figure("fig3_bic.png", "Fig. 3: BIC against the number of Gaussians (standard and the paper's form)", 1000,
           lambda: fig.bic_figure(model.space_))
    figure("fig4a_positions.png", "Fig. 4a: hand positions of the feasible generated grasps around the flask", 480,
           lambda: fig.grasp_positions_figure(feasible.position, surface))
    figure("fig4b_graspable_space.png",
           "Fig. 4b: the graspable space projected on the hand position (x-z marginal), Gaussian centres as stars",
           480, lambda: fig.graspable_space_figure(project(), surface))
    figure("fig5_synthesis.png", "Fig. 5: synthesized grasps, start poses (upper rows) and final grasps (lower rows)",
           1000, lambda: fig.grasp_grid_figure(hand, obj, synth, range(6), columns=6, initial=True))
    figure("fig6_paths.png", "Fig. 6: synthesis paths of the hand position over the graspable space", 560,
           lambda: fig.synthesis_paths_figure(project(), synth.extra["path_position"], synth.reached, surface))
    figure("physics_grid.png", "Physics: generated grasps after closing in MuJoCo (green border: held in all six "
           "gravity directions, red: dropped)", 1000,
           lambda: render_grasp_grid(hand, obj, physics.position[:12], physics.rotation[:12], physics.joints[:12],
                                     success=physics.success[:12], columns=6, width=240, height=180))
    return made


def _comparison(gen: dict, summary, synth: dict, gmr: dict, generate_time: float | None,
                t: Tolerances) -> list[list[object]]:
    """Rows of (quantity, paper, ours, note); ``t``: the exact checks' tolerances."""
    feasible, trials = PAPER["feasible"]
    variance = float(sum(summary.explained_variance_ratio))

    def pm(value: dict) -> str:
        return f"{value['mean']:.4f} +- {value['std']:.4f}"

    iterations = f"{synth['iterations_min']}-{synth['iterations_max']} (mean {synth['iterations_mean']:.1f})"
    rows = [
        ["feasible generated grasps", f"{feasible}/{trials} ({feasible / trials:.1%})",
         f"{gen['feasible']}/{gen['trials']} ({gen['feasible'] / gen['trials']:.1%})",
         f"ours: exact checks (penetration <= {1e3 * t.penetration:g} mm, >= {t.min_contacts} link contacts within "
         f"{1e3 * t.contact_distance:g} mm, epsilon > 0), up to {1 + DEFAULT_RESTARTS} rolled "
         "starts per trial" + (f"; {generate_time:.0f} s" if generate_time else "")],
        ["variance of 3 synergies", "> 90 %", f"{variance:.1%}",
         "the paper's Barrett posture set is not public; ours comes from our generated grasps"],
        ["Gaussians K (BIC)", str(PAPER["components"]),
         f"{summary.n_components} ({summary.criterion}; the paper's formula: "
         f"{summary.n_components_by_criterion.get('paper')})",
         "the paper's printed BIC counts one parameter per component, so it hardly penalizes K: its minimum is "
         "where EM happened to fit best (Fig. 3)"],
        ["iterations to the threshold", f"{PAPER['iterations'][0]}-{PAPER['iterations'][1]}", iterations,
         "ours: normalized ascent on the log-likelihood with an adaptive step, not 0.01 x the likelihood gradient; "
         "starts inside the graspable space need 0"],
        ["time per trial [ms]", f"{PAPER['time_per_trial_ms'][0]} +- {PAPER['time_per_trial_ms'][1]}",
         f"{synth['time_per_trial_ms']:.4f} (batch of {synth['trials']})", "batched NumPy; see docs/benchmarks.md"],
        ["kinematically feasible", f"{PAPER['kinematically_feasible']}/100",
         f"{synth['kinematically_feasible']}/{synth['trials']}", "joints within the MJCF limits"],
        ["distance start -> final [m]", f"{PAPER['distance_init_final_m'][0]} +- {PAPER['distance_init_final_m'][1]}",
         pm(synth["distance_init_final_m"]),
         "ours stops at the first step past the threshold, after fewer iterations; it depends on the object's size"],
        ["distance start -> nearest centre [m]",
         f"{PAPER['distance_init_nearest_center_m'][0]} +- {PAPER['distance_init_nearest_center_m'][1]}",
         pm(synth["distance_init_nearest_center_m"]), "the GMR baseline's projection moves this far"],
        ["GMR baseline time per trial [ms]", f"about {PAPER['gmr_time_ms']:.0f}",
         f"{gmr['time_per_trial_ms']:.4f} (batch of {gmr['trials']})", "batched conditional means"],
        ["GMR baseline: reached the likelihood threshold", "not given", f"{gmr['reached']}/{gmr['trials']}",
         "the projected and regressed grasp's likelihood under the joint-space GMM, against its training threshold"],
        ["GMR baseline: kinematically feasible", "not given", f"{gmr['kinematically_feasible']}/{gmr['trials']}",
         "regressed joints within the MJCF limits (the refinement clips them into the limits)"],
    ]
    return rows


def run_paper2(out: Path, figures: Path, settings: Paper2Settings, log: Console,
               ledger: Ledger | None = None) -> tuple[dict, list[Section]]:
    """Run paper 2's pipeline into ``out``; return its metrics and report sections. ``ledger``: the keys of the
    files already in ``out`` (default: ``out``'s own)."""
    s = settings
    ledger = ledger or Ledger(out)
    hand = load_robot(s.hand)
    obj = get_object(s.object)
    protocol = {"trials": s.trials, "radius": s.radius, "seed": s.seed}
    generated = step_key("generate", {"hand": s.hand, "object": s.object, "positions": s.positions,
                                      "orientations": s.orientations, "seed": s.seed})
    learned = step_key("learn", {"components": s.component_range, "seed": s.seed}, generated)
    learned_gmr = step_key("learn GMR", {"seed": s.seed}, learned)
    synthesized = step_key("synthesize", protocol, learned)
    synthesized_gmr = step_key("GMR synthesize", protocol, learned_gmr)
    validated = step_key("physics", {"generated": s.validate_generated, "seed": s.seed}, generated, synthesized,
                         synthesized_gmr)
    with log.step("paper 2: generate"):
        grasps, generate_time = _generate(out, s, hand, obj, log, ledger, generated)
    with log.step("paper 2: learn"):
        model = _learn(out / "model.h5", grasps, log, ledger, learned, component_range=s.component_range,
                       random_state=s.seed, workers=s.workers)
    with log.step("paper 2: learn GMR"):
        # The baseline gets the same number of Gaussians, so both models have the same capacity.
        gmr_model = _learn(out / "gmr_model.h5", grasps, log, ledger, learned_gmr, method=GMR_METHOD,
                           n_components=int(model.space_.n_components_), random_state=s.seed, workers=s.workers)
    with log.step("paper 2: synthesize + refine"):
        synth = _synthesize(out / "synth.h5", model, hand, obj, s, log, ledger, synthesized, paths=True)
    with log.step("paper 2: GMR synthesize + refine"):
        # The baseline's preshapes start centimetres inside the object: refine them to contact without the extra
        # retries for a high epsilon, which would cost minutes and rarely succeed there.
        gmr_synth = _synthesize(out / "gmr_synth.h5", gmr_model, hand, obj, s, log, ledger, synthesized_gmr,
                                paths=False, refine_options={"target_epsilon": 0.0})
    with log.step("paper 2: physics"):
        synth, gmr_synth, physics, raw = _physics(out, grasps, synth, gmr_synth, hand, obj, s, log, ledger, validated)
    gen_table = generation_table(grasps, hand)
    synth_table = synthesis_table(synth, hand)
    gmr_table = synthesis_table(gmr_synth, hand)
    summary = learn_summary(model)
    physics_rates = {"generated_feasible": _rate(physics), "synthesized": _rate(synth),
                     "gmr_synthesized": _rate(gmr_synth), **raw}
    with log.step("paper 2: figures"):
        log("figures: paper 2's figures 1-6 and the physics grid")
        made = _figures(figures, hand, obj, grasps, model, synth, physics, s, log, ledger, validated)

    metrics = {
        "generation": gen_table,
        "learning": {
            "n_components": summary.n_components,
            "criterion": summary.criterion,
            "n_components_by_criterion": summary.n_components_by_criterion,
            "explained_variance_ratio": list(summary.explained_variance_ratio),
            "threshold_log_likelihood": summary.threshold,
        },
        "synthesis": synth_table,
        "gmr": gmr_table,
        "physics_success_rate": physics_rates,
        "physics_generated_tested": len(physics),
        "generate_wall_time_s": generate_time,
        "paper": PAPER,
    }
    o, t = ValidationOptions(), Tolerances()
    comparison = _comparison(gen_table, summary, synth_table, gmr_table, generate_time, t)
    physics_rows = [
        ["generated (feasible, random subset)", len(physics), f"{physics_rates['generated_feasible']:.1%}"],
        ["synthesized preshapes (synergy GMM), as synthesized", len(synth),
         f"{physics_rates['synthesized_preshapes']:.1%}"],
        ["synthesized (synergy GMM), refined to contact", len(synth), f"{physics_rates['synthesized']:.1%}"],
        ["GMM + GMR baseline preshapes, as synthesized", len(gmr_synth), f"{physics_rates['gmr_preshapes']:.1%}"],
        ["GMM + GMR baseline, refined to contact", len(gmr_synth), f"{physics_rates['gmr_synthesized']:.1%}"],
    ]
    checks_rows = [
        [name, f"{table['feasible_fraction']:.0%}", f"{table['penetration_ok_fraction']:.0%}",
         f"{table['contacts_ok_fraction']:.0%}", f"{table['epsilon_positive_fraction']:.0%}"]
        for name, table in (("generated", gen_table), ("synthesized", synth_table), ("GMR baseline", gmr_table))
    ]
    sections = [
        Section(
            "Paper 2: Synergy-level Grasp Synthesis Learning (Barrett hand, spray flask)",
            ["Generate a grasp dataset by optimization, extract 3 finger synergies by PCA, model p(hand pose, "
             "synergies) with a GMM whose K is chosen by BIC, and synthesize new grasps by likelihood-gradient ascent "
             "from 100 random starts; the GMM + GMR baseline of the paper's reference [12] models the joints "
             "directly. Our numbers beside the paper's:"],
            tables=[(["quantity", "paper", "ours", "note"], comparison)],
        ),
        Section(
            "Exact checks and physics",
            ["Synthesized grasps are preshapes, as the paper says: they reach the likelihood threshold but their "
             "fingers need not touch the surface, and many lie inside the object. Each preshape is refined into a "
             "grasp in contact: fingers opened, backed off along the approach axis until clear, approached until "
             "touching and closed (orientation and spread kept; retried on shifted approach lines when the grasp "
             "is weak); the exact checks below are of the refined grasps. Physics (MuJoCo, friction "
             f"{o.friction:g}): the hand is backed off {100 * o.execution.retreat:g} cm, approaches and closes with "
             "force-limited motors (the Barrett TorqueSwitch emulated) while the object rests in place, then gravity "
             f"is applied along 6 directions for {o.test_time:g} s each; a grasp holds if the object stays within "
             f"{100 * o.max_translation:g} cm and {np.rad2deg(o.max_rotation):g} degrees of its pose relative to the "
             "hand. Neither paper tests this."],
            tables=[
                Table(["grasps", "feasible", f"penetration <= {1e3 * t.penetration:g} mm",
                       f">= {t.min_contacts} contacts", "epsilon > 0"], checks_rows,
                      "Exact checks on the exact object, which stays fixed: 'feasible' passes all three. They are "
                      "geometric; physics asks more (the motors must squeeze the object and the grip must resist "
                      "gravity in every direction), so a feasible grasp can still drop below."),
                Table(["grasps tested in physics", "count", "held"], physics_rows,
                      "Physics verdicts of the same grasps; the preshapes are tested as synthesized, before "
                      "refinement."),
            ],
            figures=made,
        ),
    ]
    return metrics, sections
