"""Issue 13, item 6: hands as their makers ship them against the built-in Barrett, in the same run.

For each hand and each of the issue's objects (a 7 cm sphere, a 5 x 20 cm cylinder, a 6 x 6 x 12 cm box), this runs
``synergrasp generate`` (positions x orientations trials, all cores) and ``synergrasp validate`` once per protocol of
:data:`PROTOCOLS`, each in its own process, and prints one markdown row: feasible trials, feasible grasps held under
each protocol, seconds per trial of the generation, and the peak resident memory of any one process (``wait4``'s
``ru_maxrss``: the command's process or its largest worker). ``--keep DIR`` keeps the grasp files.

Seconds per trial are given twice: the command's wall time over its trials (process start, the hand's and object's
set-up included: most of the Barrett's 40 trials), and the marginal cost of a trial at scale, from a second
``generate`` of ``--scale`` times the trials (``(t_scaled - t) / (n_scaled - n)``; its grasps are not validated).

    python benchmarks/bench_menagerie_hands.py --hand barrett --hand ../shared/ecosystem/hands/wonik_allegro/right_hand.xml
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

OBJECTS = {"sphere 7 cm": "sphere:diameter=0.07", "cylinder 5 x 20 cm": "cylinder:diameter=0.05,height=0.2",
           "box 6 x 6 x 12 cm": "box:length=0.06,width=0.06,height=0.12"}

PROTOCOLS = {"default": [], "--squeeze-held": ["--squeeze-held"], "--at-grasp --no-hold": ["--at-grasp", "--no-hold"],
             "--protocol dexgraspbench": ["--protocol", "dexgraspbench"]}
"""The ``validate`` flags of each protocol column."""


def run(arguments: list[str]) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [MB] of one ``synergrasp`` command (and its waited-for workers)."""
    start = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "synergrasp", *arguments], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"synergrasp {' '.join(arguments)} failed: {process.stderr.read().strip()}")
    return seconds, usage.ru_maxrss / 1024.0


def generate(hand: str, spec: str, positions: int, orientations: int, out: Path) -> tuple[float, float]:
    """:func:`run` of ``synergrasp generate`` of ``positions x orientations`` trials into ``out``."""
    return run(["generate", "--hand", hand, "--object", spec, "--positions", str(positions), "--orientations",
                str(orientations), "--quiet", "--out", str(out)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--hand", action="append", required=True, help="hand name or MJCF path (repeat)")
    parser.add_argument("--positions", type=int, default=4)
    parser.add_argument("--orientations", type=int, default=10)
    parser.add_argument("--keep", metavar="DIR", help="keep the grasp files in DIR (default: a temporary folder)")
    parser.add_argument("--scale", type=int, default=10,
                        help="the marginal time's run has this many times the trials (1: no such run)")
    args = parser.parse_args()
    print("| hand | object | feasible | " + " | ".join(f"held of feasible ({name})" for name in PROTOCOLS)
          + " | s per trial | s per trial at scale | peak MB |")
    print("| --- | --- | --- | " + " | ".join("---" for _ in PROTOCOLS) + " | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(args.keep or temporary)
        folder.mkdir(parents=True, exist_ok=True)
        for hand in args.hand:
            path, _, sidecar = hand.partition("?sidecar=")
            name = (Path(path).parent.name if "/" in path else path) + (f" ({Path(sidecar).stem})" if sidecar else "")
            for label, spec in OBJECTS.items():
                grasps = folder / f"{name.replace(' ', '_')}_{spec.split(':')[0]}.h5"
                seconds, peak = generate(hand, spec, args.positions, args.orientations, grasps)
                marginal = "-"
                if args.scale > 1:
                    scaled_seconds, scaled_peak = generate(hand, spec, args.positions, args.scale * args.orientations,
                                                           folder / "scaled.h5")
                    added = (args.scale - 1) * args.positions * args.orientations
                    marginal, peak = f"{(scaled_seconds - seconds) / added:.3f}", max(peak, scaled_peak)
                held = []
                for extra in PROTOCOLS.values():
                    copy = folder / "validated.h5"
                    _, validate_peak = run(["validate", str(grasps), "--quiet", "--out", str(copy), *extra])
                    peak = max(peak, validate_peak)
                    with h5py.File(copy) as f:
                        feasible, success = f["feasible"][()], f["success"][()]
                    held.append(f"{int((feasible & success).sum())}/{int(feasible.sum())}"
                                f" ({100 * (feasible & success).sum() / max(feasible.sum(), 1):.0f} %)")
                trials = len(feasible)
                print(f"| {name} | {label} | {int(feasible.sum())}/{trials} ({100 * np.mean(feasible):.0f} %) | "
                      + " | ".join(held) + f" | {seconds / trials:.2f} | {marginal} | {peak:.0f} |", flush=True)


if __name__ == "__main__":
    main()
