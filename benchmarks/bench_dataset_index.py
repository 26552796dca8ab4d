"""The dataset driver's bookkeeping per finished object at scale (docs/scaling.md's first bottleneck): the index of
``--objects`` objects x 2 stages, each object's two rows put in as a run does.

Baseline (the first version): the whole index rewritten, atomically, after each object. Now: the rows appended to
the journal, the index rewritten at most every REWRITE_INTERVAL seconds (``_Run.put``). The baseline is timed on
``--baseline-puts`` objects (each costs a whole rewrite) and its per-object figure given; the journal on every
object of the run, its periodic rewrites included. The final index is read back with its journal and compared.

    python benchmarks/bench_dataset_index.py --objects 10000
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from synergrasp.io.dataset_index import DatasetIndex, IndexRow, index_path, read_index, write_index
from synergrasp.pipeline.dataset import DatasetSettings, _Run


def _rows(objects: int, status: str) -> list[IndexRow]:
    return [IndexRow(f"sphere:diameter={0.04 + k * 1e-6:.6f}", f"sphere-{k:08x}", stage,
                     f"objects/sphere-{k:08x}/{stage}.h5" if status == "done" else "", status, 200, 150,
                     120 if stage == "validate" else -1, 12.5, "0123456789abcdef")
            for k in range(objects) for stage in ("generate", "validate")]


def _first_with_row(index: DatasetIndex, row: IndexRow) -> DatasetIndex:
    """The first version's ``DatasetIndex.with_row``: two scans of the rows."""
    rows = [r for r in index.rows if (r.key, r.stage) != (row.key, row.stage)]
    position = next((i for i, r in enumerate(index.rows) if (r.key, r.stage) == (row.key, row.stage)), len(rows))
    rows.insert(position, row)
    return DatasetIndex(index.hand, tuple(rows), index.created)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--objects", type=int, default=10_000)
    parser.add_argument("--baseline-puts", type=int, default=20)
    args = parser.parse_args()
    pending, done = _rows(args.objects, "pending"), _rows(args.objects, "done")
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        write_index(index_path(folder), DatasetIndex("barrett", tuple(pending)))
        start = time.perf_counter()
        index = DatasetIndex("barrett", tuple(pending))
        for k in range(args.baseline_puts):  # the first version: with_row scans, and a whole rewrite per object
            for row in done[2 * k:2 * k + 2]:
                index = _first_with_row(index, row)
            write_index(index_path(folder), index)
        baseline = (time.perf_counter() - start) / args.baseline_puts
        run = _Run(folder, DatasetSettings("barrett"), DatasetIndex("barrett", tuple(pending)), workers=1, ray=None,
                   progress=None, report=None)
        start = time.perf_counter()
        slowest = 0.0
        for k in range(args.objects):
            put = time.perf_counter()
            run.put(done[2 * k:2 * k + 2])
            slowest = max(slowest, time.perf_counter() - put)
        run.save()
        total = time.perf_counter() - start
        assert read_index(index_path(folder)).rows == tuple(done)
    print(f"{args.objects} objects x 2 stages ({2 * args.objects} rows)")
    print("| driver, per finished object | mean [ms] | whole run [s] |")
    print("| --- | --- | --- |")
    print(f"| whole rewrite each time (baseline, {args.baseline_puts} objects) | {1e3 * baseline:.1f} | "
          f"{baseline * args.objects:.0f} (extrapolated) |")
    print(f"| journal, rewrite every 10 s | {1e3 * total / args.objects:.3f} | {total:.1f} |")
    print(f"slowest single put of the journal run (one with a rewrite): {1e3 * slowest:.0f} ms")


if __name__ == "__main__":
    main()
