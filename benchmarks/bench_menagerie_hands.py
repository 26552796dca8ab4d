"""Issue 13, item 6: hands as their makers ship them against the built-in Barrett, in the same run.

For each hand and each of the issue's objects (a 7 cm sphere, a 5 x 20 cm cylinder, a 6 x 6 x 12 cm box), this
generates a sample of the trials ``synergrasp generate`` runs by default (``--chunks`` of its 5 positions x 637
orientations, all cores), validates an evenly spaced sample of the feasible grasps (``--validate``) with ``synergrasp
validate`` once per protocol of :data:`PROTOCOLS`, each in its own process, and prints one markdown row: feasible
trials, validated grasps held under each protocol, seconds per trial of the generation, and the peak resident memory
of any one process (``wait4``'s ``ru_maxrss``: the command's process or its largest worker). ``--keep DIR`` keeps the
grasp files.

The default chunks (0, 5, 10, 15: 640 trials, a fifth of the default run) hold every elevation and roll of the
default grid and a quarter of its azimuths at each of four aim points. A grid of few orientations is no sample of the
default one: ``--orientations 10`` makes 2 elevations (+-45 degrees), no approach square to a cylinder's side, and
its rates differ from the default grid's by up to 40 points (docs/benchmarks.md, "The benchmark's trials").

Seconds per trial are given twice: the generation's wall time over its trials (process start and the hand's and
object's set-up included), and without the set-up, the wall time of a generation of one trial:
``(t - t_one) / (n - 1)`` (chunks differ in how hard their trials are, so a run of fewer chunks would not do).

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

from synergrasp.generate.engine import CHUNK_SIZE
from synergrasp.generate.trials import DEFAULT_ORIENTATIONS, DEFAULT_POSITIONS

OBJECTS = {"sphere 7 cm": "sphere:diameter=0.07", "cylinder 5 x 20 cm": "cylinder:diameter=0.05,height=0.2",
           "box 6 x 6 x 12 cm": "box:length=0.06,width=0.06,height=0.12"}

PROTOCOLS = {"default": [], "--squeeze-held": ["--squeeze-held"], "--at-grasp --no-hold": ["--at-grasp", "--no-hold"],
             "--protocol dexgraspbench": ["--protocol", "dexgraspbench"]}
"""The ``validate`` flags of each protocol column."""


def run(arguments: list[str], module: bool = True) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [MB] of one ``synergrasp`` command (and its waited-for workers), or of
    ``python arguments...`` (``module`` False)."""
    start = time.perf_counter()
    command = [sys.executable, "-m", "synergrasp", *arguments] if module else [sys.executable, *arguments]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(arguments)} failed: {process.stderr.read().strip()}")
    return seconds, usage.ru_maxrss / 1024.0


GENERATE = """
import sys
from synergrasp.generate import generate_grasps
from synergrasp.io.grasps import write_grasps
hand, spec, positions, orientations, chunks, out = sys.argv[1:]
write_grasps(out, generate_grasps(hand, spec, positions=int(positions), orientations=int(orientations),
                                  chunks=[int(k) for k in chunks.split(",")], hand_name=hand, object_name=spec))
"""
"""What ``synergrasp generate`` runs (the library's :func:`~synergrasp.generate.generate_grasps`), for chunks of its
trials (the command line solves them all)."""


def generate(hand: str, spec: str, positions: int, orientations: int, chunks: list[int], out: Path
             ) -> tuple[float, float]:
    """:func:`run` of the generation of ``chunks`` of ``positions x orientations`` trials into ``out``."""
    return run(["-c", GENERATE, hand, spec, str(positions), str(orientations), ",".join(map(str, chunks)), str(out)],
               module=False)


def validation_sample(grasps: Path, count: int, out: Path) -> None:
    """Write ``count`` of the feasible grasps of ``grasps``, evenly spaced in trial order (all if fewer), to ``out``."""
    from synergrasp.io.grasps import read_grasps, write_grasps

    rows = read_grasps(grasps)
    feasible = np.flatnonzero(rows.feasible)
    pick = feasible if len(feasible) <= count else feasible[np.round(np.linspace(0, len(feasible) - 1, count))
                                                            .astype(np.int64)]
    write_grasps(out, rows.select(pick))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--hand", action="append", required=True, help="hand name or MJCF path (repeat)")
    parser.add_argument("--positions", type=int, default=DEFAULT_POSITIONS)
    parser.add_argument("--orientations", type=int, default=DEFAULT_ORIENTATIONS)
    parser.add_argument("--chunks", default="0,5,10,15",
                        help=f"the chunks ({CHUNK_SIZE} trials each, in trial order) generated (default: 0,5,10,15)")
    parser.add_argument("--validate", type=int, default=100, help="feasible grasps validated per protocol")
    parser.add_argument("--keep", metavar="DIR", help="keep the grasp files in DIR (default: a temporary folder)")
    args = parser.parse_args()
    chunks = [int(k) for k in args.chunks.split(",")]
    print("| hand | object | feasible | " + " | ".join(f"held of validated ({name})" for name in PROTOCOLS)
          + " | s per trial | set-up s | s per trial less set-up | peak MB |")
    print("| --- | --- | --- | " + " | ".join("---" for _ in PROTOCOLS) + " | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(args.keep or temporary)
        folder.mkdir(parents=True, exist_ok=True)
        for hand in args.hand:
            path, _, sidecar = hand.partition("?sidecar=")
            name = (Path(path).parent.name if "/" in path else path) + (f" ({Path(sidecar).stem})" if sidecar else "")
            for label, spec in OBJECTS.items():
                grasps = folder / f"{name.replace(' ', '_')}_{spec.split(':')[0]}.h5"
                seconds, peak = generate(hand, spec, args.positions, args.orientations, chunks, grasps)
                with h5py.File(grasps) as f:
                    feasible = f["feasible"][()]
                # the set-up (process start, the hand's and object's, the workers'): a run of one trial
                setup_seconds, setup_peak = generate(hand, spec, 1, 1, [0], folder / "one.h5")
                peak = max(peak, setup_peak)
                marginal = (seconds - setup_seconds) / (len(feasible) - 1)
                sample = folder / f"{grasps.stem}_validated.h5"
                validation_sample(grasps, args.validate, sample)
                held = []
                for extra in PROTOCOLS.values():
                    copy = folder / "validated.h5"
                    _, validate_peak = run(["validate", str(sample), "--quiet", "--out", str(copy), *extra])
                    peak = max(peak, validate_peak)
                    with h5py.File(copy) as f:
                        success = f["success"][()]
                    held.append(f"{int(success.sum())}/{len(success)} ({100 * success.mean():.0f} %)")
                trials = len(feasible)
                print(f"| {name} | {label} | {int(feasible.sum())}/{trials} ({100 * np.mean(feasible):.0f} %) | "
                      + " | ".join(held) + f" | {seconds / trials:.4f} | {setup_seconds:.1f} | {marginal:.4f} | "
                      f"{peak:.0f} |", flush=True)


if __name__ == "__main__":
    main()
