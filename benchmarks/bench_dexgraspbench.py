"""Issue 14, item 4: our ``validate --protocol dexgraspbench`` against the DexGraspBench benchmark's own evaluation, on
the benchmark's grasp records, in the same run: verdict agreement (and Cohen's kappa) and user CPU time per grasp,
one process each.

The benchmark is a peer, never a dependency: give its source tree (``git archive`` of JYChen18/DexGraspBench, with
the hand meshes its XML needs) and a Python that runs it (its pins: mujoco 3.3.2, numpy 1.26.4, torch for imports).
It is run as its README says (``src/main.py task=eval``) on ``output/<exp>_<hand>/graspdata`` under its tree; we
import every folder of records there (``synergrasp import``) with ``--hand-xml`` (the benchmark's hand XML, its
meshes found) and validate each file in one process.

    python benchmarks/bench_dexgraspbench.py --peer-python /tmp/dgb_peer/venv/bin/python \\
        --peer-repo /tmp/dgb_peer/repo --exp example --hand shadow --hand-xml /tmp/s26/dgbhand/right_hand.xml \\
        --repeats 5
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np


def user_seconds(command: list[str], cwd: str | None = None) -> float:
    """User CPU seconds of a command and the processes it waited for (``wait4``)."""
    process = subprocess.Popen(command, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(process.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(command)} failed: {process.stderr.read().strip()[-2000:]}")
    return usage.ru_utime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--peer-python", required=True)
    parser.add_argument("--peer-repo", required=True)
    parser.add_argument("--exp", default="example")
    parser.add_argument("--hand", default="shadow")
    parser.add_argument("--hand-xml", required=True, help="the benchmark's hand XML with its meshes found")
    parser.add_argument("--repeats", type=int, default=3, help="alternating runs of each (default %(default)s)")
    args = parser.parse_args()
    repo = Path(args.peer_repo)
    save = repo / "output" / f"{args.exp}_{args.hand}"
    grasp_dir = save / "graspdata"
    theirs_runs, ours_runs = [], []
    with tempfile.TemporaryDirectory() as folder:
        files = []
        for index, records in enumerate(sorted({path.parent for path in grasp_dir.rglob("*.npy")})):
            out = Path(folder) / f"grasps_{index}.h5"
            subprocess.run([sys.executable, "-m", "synergrasp", "import", str(records), "--hand", args.hand_xml,
                            "--no-check", "--out", str(out), "--quiet"], check=True, stdout=subprocess.DEVNULL)
            files.append((records, out))
        # The machine's speed drifts by 10-40 % over minutes: the two run alternately, and the pairs are compared.
        def run_theirs() -> None:
            shutil.rmtree(save / "evaluation", ignore_errors=True)
            shutil.rmtree(save / "succgrasp", ignore_errors=True)
            theirs_runs.append(user_seconds([args.peer_python, "src/main.py", "task=eval", f"exp_name={args.exp}",
                                             f"hand={args.hand}", "n_worker=1"], cwd=str(repo)))

        def run_ours() -> None:
            ours_runs.append(sum(user_seconds([sys.executable, "-m", "synergrasp", "validate", str(out), "--protocol",
                                               "dexgraspbench", "--workers", "1", "--quiet"]) for _, out in files))

        for repeat in range(args.repeats):  # in turn first, so that neither always meets a slower machine
            for run in (run_theirs, run_ours) if repeat % 2 == 0 else (run_ours, run_theirs):
                run()
        ours, theirs = [], []
        for records, out in files:
            with h5py.File(out) as f:
                ours += f["success"][()].tolist()
            names = sorted(records.glob("*.npy"), key=lambda p: int(p.stem) if p.stem.isdigit() else 1 << 30)
            for path in names:
                record = np.load(save / "evaluation" / path.relative_to(grasp_dir), allow_pickle=True).item()
                theirs.append(bool(record["succ_flag"]))
    ours_array, theirs_array = np.array(ours, dtype=bool), np.array(theirs, dtype=bool)
    agree = float(np.mean(ours_array == theirs_array))
    p_ours, p_theirs = ours_array.mean(), theirs_array.mean()
    chance = p_ours * p_theirs + (1 - p_ours) * (1 - p_theirs)
    kappa = (agree - chance) / (1 - chance) if chance < 1 else float("nan")
    count = len(ours)
    ratios = np.array(ours_runs) / np.array(theirs_runs)
    print("CPU s per grasp, run by run (ours / benchmark): "
          + ", ".join(f"{o / count:.2f} / {t / count:.2f}" for o, t in zip(ours_runs, theirs_runs)))
    print(f"| grasps | held (ours) | held (benchmark) | same verdict | kappa | CPU s per grasp (ours, median) "
          f"| CPU s per grasp (benchmark, median) | ours / benchmark (median of {len(ratios)} pairs) |\n"
          f"| --- | --- | --- | --- | --- | --- | --- | --- |\n"
          f"| {count} | {int(ours_array.sum())} | {int(theirs_array.sum())} | {100 * agree:.1f} % | {kappa:.2f} "
          f"| {np.median(ours_runs) / count:.2f} | {np.median(theirs_runs) / count:.2f} "
          f"| {np.median(ratios):.2f} (range {ratios.min():.2f}-{ratios.max():.2f}) |")


if __name__ == "__main__":
    main()
