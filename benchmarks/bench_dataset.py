"""A dataset over many objects (issue 17, item 5): wall time and grasps per second for 1 and 2 local worker
processes and for a local Ray cluster of 2 CPUs, and Ray's overhead per task.

The objects: spheres, cylinders and boxes of paper 1's sizes and the shared YCB meshes (when
``../shared/ecosystem`` is there), generate only, on the Barrett. Each configuration builds the dataset into a new
folder; the shards of the three are compared (they must be equal). Peak memory: the largest peak resident set of
the two local worker processes (``/proc/PID/status`` VmHWM). Ray's overhead: the mean time of 200 tasks that do
nothing, on the same cluster.

    python benchmarks/bench_dataset.py --objects 20 --trials 200     # the issue's size
    python benchmarks/bench_dataset.py --objects 8 --trials 24       # a quick one
    python benchmarks/bench_dataset.py --repeat 3                    # the local runs three times, alternately
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from synergrasp.io import read_grasps
from synergrasp.objects.collection import ObjectEntry
from synergrasp import parallel
from synergrasp.parallel import close_workers, run_ray_tasks
from synergrasp.pipeline.dataset import DatasetSettings, build_dataset, shard_path

YCB = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "objects" / "ycb"


def objects(count: int) -> list[ObjectEntry]:
    """``count`` objects: the YCB meshes first (if present), then parametric ones of varied sizes."""
    meshes = sorted(str(p) for p in YCB.glob("*/0*.obj") if "collision" not in p.name) if YCB.is_dir() else []
    specs = [*meshes]
    for k in range(count):
        d = 0.045 + 0.005 * (k % 6)
        specs += [f"sphere:diameter={d + 0.01:g}", f"cylinder:diameter={d:g},height={0.15 + 0.01 * (k % 5):g}",
                  f"box:length={d:g},width={d - 0.01:g},height={0.12 + 0.01 * (k % 4):g}"]
    return [ObjectEntry(spec) for spec in specs[:count]]


def _peak_memory_mb(pid: int) -> float:
    """The peak resident set [MB] of process ``pid`` (Linux: VmHWM)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _cpu_seconds(pids: list[int] = ()) -> float:
    """User + system CPU time [s] of this process and of the live processes ``pids`` (``/proc/PID/stat``)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    ticks = os.sysconf("SC_CLK_TCK")
    others = sum(sum(int(v) for v in Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[11:13])
                 for pid in pids)
    return own.ru_utime + own.ru_stime + others / ticks


def _nothing(state: object) -> None:
    return None


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--objects", type=int, default=20)
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=1,
                        help="run the two local configurations this many times, alternately (a shared machine's "
                        "speed drifts between runs); the ratio is of the medians")
    args = parser.parse_args()
    entries = objects(args.objects)
    settings = DatasetSettings(hand="barrett", trials=args.trials, stages=("generate",))
    root = Path(tempfile.mkdtemp(prefix="bench_dataset_"))
    rows, memory_mb = [], 0.0
    cpu = {}
    local: dict[int, list[float]] = {1: [], 2: []}
    for repeat in range(args.repeat):
        for workers in (1, 2):
            folder = root / f"local{workers}"
            if folder.exists():
                shutil.rmtree(folder)
            start, used = time.perf_counter(), _cpu_seconds()
            result = build_dataset(entries, folder, settings, workers=workers)
            name = f"{workers} local worker{'s' if workers > 1 else ''}" + (f", run {repeat + 1}" if args.repeat > 1
                                                                          else "")
            local[workers].append(time.perf_counter() - start)
            rows.append((name, local[workers][-1], result))
            pids = list(parallel._POOL["pool"]._processes) if workers > 1 else []
            cpu[name] = _cpu_seconds(pids) - used
            if workers > 1:
                memory_mb = max(memory_mb, *(_peak_memory_mb(pid) for pid in pids))
            close_workers()
    port = _free_port()
    ray = Path(sys.executable).parent / "ray"
    head = subprocess.Popen([str(ray), "start", "--head", "--block", "--node-ip-address", "127.0.0.1", "--port",
                             str(port), "--num-cpus", "2", "--include-dashboard", "false", "--disable-usage-stats"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        time.sleep(8.0)
        address = f"127.0.0.1:{port}"
        start = time.perf_counter()
        result = build_dataset(entries, root / "ray", settings, ray=address)
        rows.append(("Ray, 2 CPUs", time.perf_counter() - start, result))
        run_ray_tasks(_nothing, [()] * 20, address=address)  # workers started
        start = time.perf_counter()
        run_ray_tasks(_nothing, [()] * 200, address=address)
        per_task = (time.perf_counter() - start) / 200
    finally:
        head.send_signal(signal.SIGTERM)
        head.wait(timeout=60)
    for entry in entries:  # the same shards everywhere
        reference = read_grasps(shard_path(root / "local1", entry, "generate")).columns()
        for name in ("local2", "ray"):
            other = read_grasps(shard_path(root / name, entry, "generate")).columns()
            for column, value in reference.items():
                np.testing.assert_array_equal(other[column], value, err_msg=f"{name} {entry.spec} {column}")
    grasps = sum(r.grasps for r in rows[0][2].index.rows)
    print(f"{len(entries)} objects x {args.trials} trials ({grasps} grasps), generate, barrett; shards equal in all")
    baseline = float(np.median(local[1]))
    print("| run | wall time [s] | CPU time [s] | grasps per second | against 1 worker (median) |")
    print("| --- | --- | --- | --- | --- |")
    for name, seconds, _ in rows:
        used = f"{cpu[name]:.1f}" if name in cpu else ""
        print(f"| {name} | {seconds:.1f} | {used} | {grasps / seconds:.2f} | {baseline / seconds:.2f}x |")
    if args.repeat > 1:
        one, two = (float(np.median(local[w])) for w in (1, 2))
        print(f"Medians of {args.repeat} runs: 1 local worker {one:.1f} s, 2 local workers {two:.1f} s: "
              f"{one / two:.2f}x")
    print(f"Ray overhead per task (200 empty tasks, 2 CPUs): {per_task * 1e3:.2f} ms; peak memory of a local worker "
          f"process: {memory_mb:.0f} MB")


if __name__ == "__main__":
    main()
