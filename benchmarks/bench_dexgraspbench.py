"""Issue 14, item 4: our ``validate --protocol dexgraspbench`` against the DexGraspBench benchmark's own evaluation, on
the benchmark's grasp records, in the same run: verdict agreement (and Cohen's kappa) and user CPU time per grasp,
one process each.

The benchmark is a peer, never a dependency: give its source tree (``git archive`` of JYChen18/DexGraspBench, with
the hand meshes its XML needs) and a Python that runs it (its pins: mujoco 3.3.2, numpy 1.26.4, torch for imports).
It is run as its README says (``src/main.py task=eval``) on ``output/<exp>_<hand>/graspdata`` under its tree; we
import every folder of records there (``synergrasp import``) with ``--hand-xml`` (the benchmark's hand XML, its
meshes found) and validate each file in one process.

    python benchmarks/bench_dexgraspbench.py --peer-python /tmp/dgb_peer/venv/bin/python \\
        --peer-repo /tmp/dgb_peer/repo --exp example --hand shadow --hand-xml /tmp/s26/dgbhand/right_hand.xml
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
    args = parser.parse_args()
    repo = Path(args.peer_repo)
    save = repo / "output" / f"{args.exp}_{args.hand}"
    grasp_dir = save / "graspdata"
    shutil.rmtree(save / "evaluation", ignore_errors=True)
    shutil.rmtree(save / "succgrasp", ignore_errors=True)
    theirs_seconds = user_seconds([args.peer_python, "src/main.py", "task=eval", f"exp_name={args.exp}",
                                   f"hand={args.hand}", "n_worker=1"], cwd=str(repo))
    ours_seconds, ours, theirs = 0.0, [], []
    with tempfile.TemporaryDirectory() as folder:
        for records in sorted({path.parent for path in grasp_dir.rglob("*.npy")}):
            out = Path(folder) / "grasps.h5"
            subprocess.run([sys.executable, "-m", "synergrasp", "import", str(records), "--hand", args.hand_xml,
                            "--no-check", "--out", str(out), "--quiet"], check=True, stdout=subprocess.DEVNULL)
            ours_seconds += user_seconds([sys.executable, "-m", "synergrasp", "validate", str(out), "--protocol",
                                          "dexgraspbench", "--workers", "1", "--quiet"])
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
    print(f"| grasps | held (ours) | held (benchmark) | same verdict | kappa | CPU s per grasp (ours) "
          f"| CPU s per grasp (benchmark) |\n| --- | --- | --- | --- | --- | --- | --- |\n"
          f"| {count} | {int(ours_array.sum())} | {int(theirs_array.sum())} | {100 * agree:.1f} % | {kappa:.2f} "
          f"| {ours_seconds / count:.2f} | {theirs_seconds / count:.2f} |")


if __name__ == "__main__":
    main()
