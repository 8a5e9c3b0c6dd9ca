"""The import's cost per episode: scripted demos of robosuite's stock Lift and PickPlaceCan recorded through
robosuite's own collection path (``tests.stock_demos``), then each demo imported as an episode (replayed in
its own model, rendered in three cameras with depth and labels, its mesh, pads and supports taken from the model).
Prints, per demo, its frames and the import's CPU seconds (replay, render, whole job in this process), and the
milliseconds per frame and camera.

    python benchmarks/bench_import.py --out demos --seeds 0 1 2 3 --size 128 --robot-visual lowpoly
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

CAMERAS = ["agentview", "robot0_eye_in_hand", {"name": "side", "pos": [0.6, -0.9, 1.4], "lookat": [0, 0, 0.85]}]


def main(argv=None) -> int:
    from pose6daug.sources.demos import list_demos
    from pose6daug.sources.hdf5 import import_demo
    from tests.stock_demos import record

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--robot-visual", choices=["full", "lowpoly"], default="lowpoly")
    args = ap.parse_args(argv)
    out = Path(args.out)
    print(
        "| task | demo | frames | replay CPU s | render CPU s | import CPU s | ms per frame | ms per frame and camera |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for task in ("Lift", "PickPlaceCan"):
        path = out / task / "demo.hdf5"
        if not path.exists():
            record(task, args.seeds, out / task)
        for demo in list_demos(path):
            spec = {"episode": f"{task}_{demo}", "hdf5": str(path), "demo": demo, "cameras": CAMERAS,
                    "render": {"width": args.size, "height": args.size, "robot_visual": args.robot_visual}}  # fmt: skip
            t0 = time.process_time()
            meta = import_demo(spec, out / "episodes" / spec["episode"])
            cpu = time.process_time() - t0
            c = meta["cpu_seconds"]
            per_frame = 1000 * cpu / meta["n_frames"]
            print(f"| {task} | {demo} | {meta['n_frames']} | {c['replay']:.1f} | {c['render']:.1f} | {cpu:.1f} | "
                  f"{per_frame:.0f} | {per_frame / len(CAMERAS):.0f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
