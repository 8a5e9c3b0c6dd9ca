"""Object library stage (rules ``objects`` and ``object_library``).

python -m pose6daug.objects build --spec '{"id": "can_0", ...}' --out results/objects/can_0
python -m pose6daug.objects sheet --out-json results/objects/library.json --out-png sheet.png DIR [DIR ...]
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import numpy as np

from pose6daug.core import cli
from pose6daug.core.io_utils import write_json
from pose6daug.objects.library import build_object, load_object

log = logging.getLogger("pose6daug.objects")


def contact_sheet(dirs: list[Path], columns: int = 6):
    """Thumbnails of library objects in a grid, captioned with id, split and size (cm)."""
    from PIL import Image, ImageDraw

    thumbs = [Image.open(d / "thumb.png").convert("RGB") for d in dirs]
    w, h = thumbs[0].size
    rows = (len(thumbs) + columns - 1) // columns
    sheet = Image.new("RGB", (columns * w, rows * (h + 14)), "white")
    draw = ImageDraw.Draw(sheet)
    for i, (d, t) in enumerate(zip(dirs, thumbs, strict=False)):
        info = load_object(d)
        x, y = (i % columns) * w, (i // columns) * (h + 14)
        sheet.paste(t, (x, y))
        dims = "x".join(f"{v * 100:.0f}" for v in info.dims_m)
        draw.text((x + 3, y + h + 1), f"{info.id} [{info.split}] {dims}cm", fill="black")
    return sheet


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="generate one library entry")
    b.add_argument("--spec", required=True, help="object spec as JSON")
    b.add_argument("--out", required=True)
    s = sub.add_parser("sheet", help="index and contact sheet of built entries")
    s.add_argument("--out-json", required=True)
    s.add_argument("--out-png", required=True)
    s.add_argument("dirs", nargs="+")
    args = ap.parse_args(argv)
    if args.cmd == "build":
        info = build_object(json.loads(args.spec), args.out)
        log.info(
            "built %s: %s, %s, dims %s m, mass %.3f kg, drop test %s",
            info["id"],
            info["category"],
            info["split"],
            np.round(info["dims_m"], 3).tolist(),
            info["physics"]["mass_kg"],
            info["drop_test"],
        )
    else:
        dirs = [Path(d) for d in args.dirs]
        index = {}
        for d in dirs:
            info = load_object(d)
            index[info.id] = {
                "dir": str(d),
                "category": info.category,
                "split": info.split,
                "dims_m": info.dims_m.tolist(),
                "mass_kg": info.mass_kg,
            }
        sheet = contact_sheet(dirs)
        tmp = Path(args.out_png).with_name(f".{Path(args.out_png).name}.tmp.png")
        sheet.save(tmp)
        tmp.replace(args.out_png)
        write_json(args.out_json, index)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
