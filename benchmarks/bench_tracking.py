"""The RGB-D marker tracker (issue 15, item 3) on rendered demonstrations: fingertip and palm error against the
rendered truth, grasps left out, and CPU time per frame.

    python benchmarks/bench_tracking.py --subjects 5 --seed 0
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from synergrasp.demonstration.synthetic import synthesize_demonstrations
from synergrasp.demonstration.tracking import track_folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--subjects", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        start = time.process_time()
        synthesize_demonstrations(folder, args.subjects, args.seed, rgbd=True)
        render_seconds = time.process_time() - start
        tip_errors, palm_errors, depths, left_out, seconds = [], [], [], 0, 0.0
        for frames in sorted((Path(folder) / "rgbd").iterdir()):
            scene = json.loads((frames / "scene.json").read_text())
            truth = np.array(scene["truth"]["markers_camera"])
            start = time.process_time()
            tracked = track_folder(frames, scene["hand_length"])
            seconds += time.process_time() - start
            depths.append(float(np.linalg.norm(truth.mean(axis=0))))
            seen = tracked.confidence > 0
            left_out += int(not seen.all())
            tip_errors += list(np.linalg.norm(tracked.markers[:5] - truth[:5], axis=1)[seen[:5]])
            palm_errors += list(np.linalg.norm(tracked.markers[5:] - truth[5:], axis=1)[seen[5:]])
        count = len(depths)
    tips = 1000 * np.array(tip_errors)
    print(f"| grasps | camera distance [m] | fingertips seen | fingertip error mean / median / max [mm] "
          f"| palm marker error mean [mm] | grasps left out | CPU s per frame (track) "
          f"| CPU s per grasp (demonstrate --rgbd, reach and render) |\n"
          f"| --- | --- | --- | --- | --- | --- | --- | --- |\n"
          f"| {count} | {min(depths):.2f}-{max(depths):.2f} | {len(tip_errors)} of {5 * count} "
          f"| {tips.mean():.2f} / {np.median(tips):.2f} / {tips.max():.2f} | {1000 * np.mean(palm_errors):.2f} "
          f"| {left_out} | {seconds / count:.3f} | {render_seconds / count:.3f} |")


if __name__ == "__main__":
    main()
