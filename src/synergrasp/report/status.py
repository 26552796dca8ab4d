"""The published numbers, written from a demo run's ``metrics.json``, never typed by hand.

``docs/status.md`` and ``README.md`` hold blocks between ``<!-- numbers:NAME:begin -->`` and
``<!-- numbers:NAME:end -->`` markers; this module writes them from one run's metrics, together with the run's
versions and machine, and keeps a copy of those metrics as ``docs/metrics.json``::

    python -m synergrasp.report.status RUN/metrics.json [--compare OTHER/metrics.json]   # copy, rewrite the blocks
    python -m synergrasp.report.status docs/metrics.json --check  # exit 1 if a block is not what the metrics say

``--compare`` names a run of the same code on other dependency versions (e.g. another MuJoCo): the results that
differ between the two go into ``docs/benchmarks.md``.

The prose around the blocks is written by hand and quotes no measured number.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from synergrasp.errors import FileFormatError
from synergrasp.progress import format_duration

METRICS_COPY = Path("docs/metrics.json")
"""Where the metrics the published numbers come from are kept, relative to the repository root."""


def _percent(value: float | None, digits: int = 0) -> str:
    return "n/a" if value is None else f"{100 * value:.{digits}f} %"


def _step_minutes(metrics: Mapping[str, Any]) -> float:
    return sum(metrics.get("step_seconds", {}).values()) / 60


def _further_seeds(metrics: Mapping[str, Any]) -> tuple[list[int], float]:
    """The run's further demonstration seeds (paper 1 run again for each, after the demo's own) and their minutes."""
    further = [o for o in metrics.get("paper1", {}).get("seeds", ()) if "seconds" in o]
    return [o["seed"] for o in further], sum(o["seconds"] for o in further) / 60


def _demo_minutes(metrics: Mapping[str, Any]) -> float:
    """The demo's own steps' minutes, without its further demonstration seeds."""
    return _step_minutes(metrics) - _further_seeds(metrics)[1]


def _provenance(metrics: Mapping[str, Any]) -> list[str]:
    env = metrics.get("environment")
    if not env:
        raise FileFormatError("metrics.json has no 'environment': it was written by an older synergrasp demo")
    machine, packages = env["machine"], env["packages"]
    versions = ", ".join(f"{name} {version}" for name, version in packages.items() if version)
    blas = ", ".join(f"{b['internal_api']}{' ' + b['version'] if b.get('version') else ''} ({b['num_threads']} "
                     "threads)" for b in env.get("blas", []))
    return [
        f"From one `synergrasp demo` run (synergrasp {metrics['synergrasp_version']}, {env['date_utc']} UTC) on "
        f"{machine['cpu']}, {machine['cores']} cores, {machine['memory_gib']} GiB, {machine['os']}; Python "
        f"{env['python']}, {versions}{'; BLAS: ' + blas if blas else ''}. The versions are those of "
        "`constraints.txt`; the run's metrics are kept in `docs/metrics.json`.",
    ]


def _table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    return lines + ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]


def _steps(metrics: Mapping[str, Any]) -> list[str]:
    steps = metrics.get("step_seconds", {})
    rows = [[name, format_duration(seconds)] for name, seconds in steps.items()]
    total = f"**{format_duration(sum(steps.values()))}**"
    return _table(["step", "wall time"], rows + [["**total**", total]])


def _headline(metrics: Mapping[str, Any]) -> dict[str, str]:
    """The results a dependency version can move, by name, as text."""
    found: dict[str, str] = {}
    if "paper1" in metrics:
        grasps = metrics["paper1"]["experiment"]["grasps"]
        n = metrics["paper1"]["networks"]
        found["paper 1: held with / without correction"] = (
            f"{sum(g['success'] for g in grasps)}/{len(grasps)} / "
            f"{sum(g['success_without_correction'] for g in grasps)}/{len(grasps)}")
        found["paper 1: placed grasps that lift"] = f"{metrics['paper1']['mapping']['placed_holding']}"
        found["paper 1: ensemble MSE hand / arm"] = f"{n['hand']['mse_ensemble']:.3g} / {n['arm']['mse_ensemble']:.3g}"
    if "paper2" in metrics:
        p = metrics["paper2"]
        rates = p["physics_success_rate"]
        found["paper 2: feasible generated"] = f"{p['generation']['feasible']}/{p['generation']['trials']}"
        found["paper 2: K (standard BIC / paper's)"] = (f"{p['learning']['n_components']} / "
                                                        f"{p['learning']['n_components_by_criterion'].get('paper')}")
        found["paper 2: held, refined synthesized / GMR"] = (f"{_percent(rates['synthesized'])} / "
                                                              f"{_percent(rates['gmr_synthesized'])}")
    if metrics.get("step_seconds"):
        found["demo wall time (without further seeds)"] = format_duration(60 * _demo_minutes(metrics))
    return found


def _versions(metrics: Mapping[str, Any]) -> str:
    packages = metrics["environment"]["packages"]
    return ", ".join(f"{name} {version}" for name, version in packages.items() if version)


def benchmarks_block(metrics: Mapping[str, Any], compare: Mapping[str, Any] | None = None) -> str:
    """The numbers block of ``docs/benchmarks.md``: the demo's step times and, with ``compare`` (a run of the same
    commit on other dependency versions), the results that differ between the two."""
    env = metrics["environment"]
    lines = [f"`synergrasp demo` on {env['machine']['cpu']} ({env['machine']['cores']} cores), {env['date_utc']} UTC, "
             f"{_versions(metrics)}:", "", *_steps(metrics)]
    if compare is not None:
        ours, theirs = metrics["environment"]["packages"], compare["environment"]["packages"]
        changed = [name for name in ours if ours[name] != theirs.get(name)]
        header = ["result", *(", ".join(f"{name} {packages.get(name)}" for name in changed) or "same versions"
                              for packages in (ours, theirs))]
        mine, other = _headline(metrics), _headline(compare)
        rows = [[name, mine[name], other.get(name, "-")] for name in mine]
        lines += ["", f"The same code with other versions of the packages named (the other run: "
                  f"{compare['environment']['machine']['cpu']}, {compare['environment']['date_utc']} UTC):", "",
                  *_table(header, rows)]
    return "\n".join(lines) + "\n"


def _paper2(p: Mapping[str, Any]) -> list[str]:
    gen, learning, synth, gmr = p["generation"], p["learning"], p["synthesis"], p["gmr"]
    paper_feasible, paper_trials = p["paper"]["feasible"]
    rates, tested = p["physics_success_rate"], p["physics_generated_tested"]
    variance = sum(learning["explained_variance_ratio"])
    by = learning["n_components_by_criterion"]
    wall = p.get("generate_wall_time_s")
    lines = [
        "### Paper 2: Barrett hand, spray flask",
        "",
        f"- Generation: {gen['feasible']}/{gen['trials']} trials feasible ({_percent(gen['feasible'] / gen['trials'], 1)}"
        f"; paper {paper_feasible}/{paper_trials} = {_percent(paper_feasible / paper_trials, 1)})"
        + (f", {format_duration(wall)} wall time." if wall else "."),
        f"- Synergies: {len(learning['explained_variance_ratio'])} hold {_percent(variance, 1)} of the joint variance "
        f"(paper > {_percent(p['paper']['synergy_variance'])}).",
        f"- Gaussians: K = {learning['n_components']} by the {learning['criterion']} (paper "
        f"{p['paper']['components']}); the paper's printed BIC picks {by.get('paper')}.",
        f"- Synthesis ({synth['trials']} trials): {synth['reached']} reach the likelihood threshold in "
        f"{synth['iterations_min']}-{synth['iterations_max']} iterations (paper {p['paper']['iterations'][0]}-"
        f"{p['paper']['iterations'][1]}), {synth['time_per_trial_ms']:.3f} ms per trial in one batch (paper "
        f"{p['paper']['time_per_trial_ms'][0]} ms), {synth['kinematically_feasible']} kinematically feasible "
        f"(paper {p['paper']['kinematically_feasible']}); start -> final {synth['distance_init_final_m']['mean']:.3f} "
        f"m, start -> nearest centre {synth['distance_init_nearest_center_m']['mean']:.3f} m.",
        f"- GMM + GMR baseline (same K): {gmr['reached']}/{gmr['trials']} reach the threshold, "
        f"{gmr['kinematically_feasible']}/{gmr['trials']} kinematically feasible, {gmr['time_per_trial_ms']:.3f} ms "
        "per trial.",
        "",
        *_table(["grasps", "exact checks feasible", "held in physics"], [
            [f"generated (feasible, {tested} at random)", "100 %", _percent(rates["generated_feasible"])],
            ["synthesized preshapes, as synthesized", "-", _percent(rates["synthesized_preshapes"])],
            ["synthesized, refined to contact", _percent(synth["feasible_fraction"]), _percent(rates["synthesized"])],
            ["GMR preshapes, as synthesized", "-", _percent(rates["gmr_preshapes"])],
            ["GMR, refined to contact", _percent(gmr["feasible_fraction"]), _percent(rates["gmr_synthesized"])],
        ]),
    ]
    return lines


def _paper1(p: Mapping[str, Any]) -> list[str]:
    d, m, n, e = p["demonstrations"], p["mapping"], p["networks"], p["experiment"]
    families = ", ".join(f"{count} {family}" for family, count in d["families"].items())
    tips = m["fingertip_error_m"]
    arm = m["arm"]
    grasps = e["grasps"]
    held = sum(g["success"] for g in grasps)
    held_without = sum(g["success_without_correction"] for g in grasps)
    rows = [[g["object"], g["grasp"], "yes" if g["seen_in_training"] else "no", "yes" if g["success"] else "no",
             "yes" if g["success_without_correction"] else "no"] for g in grasps]
    hand_variance = sum(m["hand_synergy_variance_ratio"])
    return [
        "### Paper 1: SCHUNK SVH on the KUKA LWR 4+",
        "",
        f"- Demonstrations: {d['count']} ({families}) by {d['subjects']} synthetic subjects.",
        f"- Fingertip mapping error: {1e3 * tips['motor_clik']['mean']:.1f} mm mean by motor CLIK, "
        f"{1e3 * tips['synergy_clik']['mean']:.1f} mm by synergy CLIK.",
        f"- Arm mapping, palm position error: direct {1e3 * arm['direct']['palm_position_error']['mean']:.1f} mm "
        f"mean, human-like {1e3 * arm['human_like']['palm_position_error']['mean']:.1f} mm mean (worst "
        f"{1e3 * arm['human_like']['palm_position_error']['max']:.0f} mm).",
        f"- Placed grasps that lift their object in MuJoCo: {m['placed_holding']}/{d['count']}; "
        f"{len(m['hand_synergy_variance_ratio'])} hand synergies hold {_percent(hand_variance, 1)} of their motor "
        f"variance; arm synergies {_percent(m['arm_synergy_variance_ratio']['position'], 1)} (position) and "
        f"{_percent(m['arm_synergy_variance_ratio']['orientation'], 1)} (orientation).",
        f"- Ensembles of {n['networks']}: held-out MSE hand {n['hand']['mse_ensemble']:.3g}, arm "
        f"{n['arm']['mse_ensemble']:.3g}; best network / ensemble = {n['hand']['ratio_best_network_to_ensemble']:.2f}"
        f" (hand), {n['arm']['ratio_best_network_to_ensemble']:.2f} (arm) (paper: >= "
        f"{p['paper']['best_network_to_ensemble_mse']:g}).",
        f"- Experiment: **{held}/{len(grasps)} held with the synergy-space control, {held_without}/{len(grasps)} "
        "closing straight to the networks' target.**",
        *_seed_lines(p.get("seeds", ())),
        "",
        *_table(["object", "grasp", "seen in training", "held", "held without correction"], rows),
    ]


def count_spread(counts: Sequence[int]) -> str:
    """The spread of held counts over demonstration seeds: ``mean M, LOW-HIGH``."""
    return f"mean {sum(counts) / len(counts):.1f}, {min(counts)}-{max(counts)}"


def _seed_lines(outcomes: Sequence[Mapping[str, Any]]) -> list[str]:
    """The experiment over the run's demonstration seeds (none: no line)."""
    if not outcomes:
        return []
    parts = []
    for key, name in (("success", "with the control"), ("success_without_correction", "without")):
        counts = [sum(o[key]) for o in outcomes]
        parts.append(f"{name} {', '.join(map(str, counts))} ({count_spread(counts)})")
    seeds = ", ".join(str(o["seed"]) for o in outcomes)
    return [f"- Over demonstration seeds {seeds}, each run anew: held of {len(outcomes[0]['success'])} "
            f"{parts[0]}; {parts[1]}."]


def _robots(checks: Sequence[Mapping[str, Any]]) -> list[str]:
    rows = [[c["robot"], c["kind"], c["joints"], c["actuated"], f"{c['max_site_error_m']:.1e}",
             f"{c['batched_site_poses_per_s'] / 1e6:.2f}", f"{c['batched_site_poses_per_s'] / c['loop_site_poses_per_s']:.0f}x"]
            for c in checks]
    return ["### Robots", "", *_table(["robot", "kind", "joints", "actuated", "max site error vs MuJoCo [m]",
                                      "batched site poses [million/s]", "vs a mj_kinematics loop"], rows)]


def status_block(metrics: Mapping[str, Any]) -> str:
    """The numbers block of ``docs/status.md``: provenance, step times, then each part the run holds."""
    lines = [*_provenance(metrics), ""]
    if metrics.get("step_seconds"):
        lines += [f"The run took {format_duration(60 * _step_minutes(metrics))} (each step: `docs/benchmarks.md`).", ""]
    for key, render in (("paper1", _paper1), ("paper2", _paper2), ("robots", _robots)):
        if key in metrics:
            lines += [*render(metrics[key]), ""]
    return "\n".join(lines).rstrip() + "\n"


def readme_block(metrics: Mapping[str, Any]) -> str:
    """The numbers block of ``README.md``: how long the demo took and its headline results."""
    seeds, seed_minutes = _further_seeds(metrics)
    lines = [f"On the reference machine ({metrics['environment']['machine']['cores']} cores, the versions of "
             f"`constraints.txt`) the whole demo took {_demo_minutes(metrics):.1f} min"
             + (f" (and {seed_minutes:.1f} min more for demonstration seeds {', '.join(map(str, seeds))})."
                if seeds else ".")]
    if "paper1" in metrics:
        grasps = metrics["paper1"]["experiment"]["grasps"]
        lines.append(f"Paper 1's experiment: {sum(g['success'] for g in grasps)}/{len(grasps)} grasps held with the "
                     f"synergy-space control, {sum(g['success_without_correction'] for g in grasps)}/{len(grasps)} "
                     "without.")
    if "paper2" in metrics:
        p = metrics["paper2"]
        gen, rates = p["generation"], p["physics_success_rate"]
        lines.append(f"Paper 2: {gen['feasible']}/{gen['trials']} generated grasps feasible, K = "
                     f"{p['learning']['n_components']}, {_percent(rates['synthesized'])} of the refined synthesized "
                     f"grasps and {_percent(rates['gmr_synthesized'])} of the refined GMR ones held in physics.")
    lines.append("Every number: `docs/status.md`.")
    return " ".join(lines) + "\n"


COMPARE_COPY = Path("docs/metrics-compare.json")
"""The metrics of a run of the same code on other dependency versions (optional), relative to the root."""

BLOCKS: dict[str, tuple[Path, Callable[[Mapping[str, Any], Mapping[str, Any] | None], str]]] = {
    "status": (Path("docs/status.md"), lambda metrics, compare: status_block(metrics)),
    "readme": (Path("README.md"), lambda metrics, compare: readme_block(metrics)),
    "benchmarks": (Path("docs/benchmarks.md"), benchmarks_block),
}
"""Block name -> (file relative to the repository root, writer of the run's metrics and the compared run's)."""


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- numbers:{name}:begin -->", f"<!-- numbers:{name}:end -->"


def replace_block(text: str, name: str, content: str) -> str:
    """``text`` with the block ``name`` replaced by ``content``; FileFormatError if its markers are missing."""
    begin, end = _markers(name)
    pattern = re.compile(re.escape(begin) + r"\n.*?" + re.escape(end), re.DOTALL)
    if not pattern.search(text):
        raise FileFormatError(f"no {begin} ... {end} block")
    return pattern.sub(lambda _: f"{begin}\n{content}{end}", text, count=1)


def read_metrics(path: str | Path) -> dict:
    """A demo run's ``metrics.json``; FileFormatError (one line) when it is not one."""
    try:
        metrics = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise FileFormatError(f"{path}: not a readable metrics.json ({error})") from None
    if not isinstance(metrics, dict) or "synergrasp_version" not in metrics:
        raise FileFormatError(f"{path}: not a synergrasp demo metrics.json")
    return metrics


def updated_files(metrics: Mapping[str, Any], compare: Mapping[str, Any] | None, root: Path) -> dict[Path, str]:
    """Each file of :data:`BLOCKS` under ``root`` (relative path) -> its text with its block written from the
    metrics."""
    files = {}
    for name, (relative, write) in BLOCKS.items():
        files[relative] = replace_block((root / relative).read_text(encoding="utf-8"), name, write(metrics, compare))
    return files


def stale_blocks(metrics: Mapping[str, Any], compare: Mapping[str, Any] | None, root: Path) -> list[str]:
    """The files under ``root`` whose number blocks differ from what the metrics say."""
    return [str(relative) for relative, text in updated_files(metrics, compare, root).items()
            if (root / relative).read_text(encoding="utf-8") != text]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m synergrasp.report.status", description=__doc__.split("\n")[0])
    parser.add_argument("metrics", help="a demo run's metrics.json")
    parser.add_argument("--compare", metavar="METRICS.json",
                        help=f"a run of the same code on other dependency versions (kept as {COMPARE_COPY}; default: "
                        "the kept one, if any)")
    parser.add_argument("--root", default=".", help="the repository root (default: the current folder)")
    parser.add_argument("--check", action="store_true", help="only check; exit 1 if a block is out of date")
    args = parser.parse_args(argv)
    root = Path(args.root)
    compare_path = Path(args.compare) if args.compare else root / COMPARE_COPY
    try:
        metrics = read_metrics(args.metrics)
        compare = read_metrics(compare_path) if args.compare or compare_path.exists() else None
        if args.check:
            stale = stale_blocks(metrics, compare, root)
            for relative in stale:
                print(f"{relative}: its numbers are not those of {args.metrics}", file=sys.stderr)
            return 1 if stale else 0
        updated = updated_files(metrics, compare, root)
    except KeyError as error:
        print(f"error: no {error.args[0]!r} where a demo run's metrics have one", file=sys.stderr)
        return 2
    except (FileFormatError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    for source, copy, data in ((Path(args.metrics), root / METRICS_COPY, metrics),
                               (compare_path, root / COMPARE_COPY, compare)):
        if data is not None and source.resolve() != copy.resolve():
            copy.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    for relative, text in updated.items():
        (root / relative).write_text(text, encoding="utf-8")
        print(f"wrote {relative}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
