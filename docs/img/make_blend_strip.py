"""Render docs/img/blend_strip.png: rows = 07_01 (original), 137_16 (the drunk style), the blend
(ALL at 1.0) and the blend (LOWER at 0.5); columns = four moments of one gait cycle (the same
phase in every row).  Uses ``mocapviewer render`` (the offscreen renderer) for every tile.

    python docs/img/make_blend_strip.py
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parents[2]
A = ROOT / "assets"
L16 = "376 512 621 702 799 927 1109 1264"
R16 = "328 442 575 663 748 854 1007 1194 1363"


def main():
    tmp = Path(tempfile.mkdtemp(prefix="blendstrip"))
    script = tmp / "make.txt"
    script.write_text("\n".join([
        f"load {A / '137.asf'} {A / '137_16.amc'}",
        f"load {A / '07.asf'} {A / '07_01.amc'}",
        f"left_stances 137_16.amc {L16}",
        f"right_stances 137_16.amc {R16}",
        "set_name 1 drunk",
        "left_stances 07_01.amc 63 195",
        "right_stances 07_01.amc 129 259",
        "blend_motion 07_01.amc drunk ALL 1.0 as all1",
        "blend_motion 07_01.amc drunk LOWER 0.5 as lower05",
        f"save all1 {tmp / 'all1.amc'}",
        f"save lower05 {tmp / 'lower05.amc'}",
    ]) + "\n")
    subprocess.run([sys.executable, "-m", "mocapviewer.cli", "run", str(script)], check=True, cwd=ROOT)
    # the same phases of a left step + right step: 07_01's cycle 63..195; the drunk's 512..621 (its
    # steps are mapped onto 07_01's, so the blends share 07_01's frames)
    cols = [0.0, 0.25, 0.5, 0.75]
    rows = [("07_01 (original)", A / "07.asf", A / "07_01.amc", 63, 195),
            ("137_16 (drunk style)", A / "137.asf", A / "137_16.amc", 512, 621),
            ("blend ALL 1.0", A / "07.asf", tmp / "all1.amc", 63, 195),
            ("blend LOWER 0.5", A / "07.asf", tmp / "lower05.amc", 63, 195)]
    tiles = []
    for label, asf, amc, s, e in rows:
        row = []
        for u in cols:
            f = int(round(s + u * (e - s)))
            out = tmp / f"{amc.stem}_{f}.png"
            subprocess.run([sys.executable, "-m", "mocapviewer.cli", "render", str(asf), str(amc), "--frame", str(f),
                            "--out", str(out), "--size", "320x360", "--camera", "follow"], check=True, cwd=ROOT)
            row.append((Image.open(out).convert("RGB"), f))
        tiles.append((label, row))
    w, h = 320, 360
    pad = 28
    strip = Image.new("RGB", (w * len(cols), (h + pad) * len(rows)), (30, 30, 30))
    d = ImageDraw.Draw(strip)
    for r, (label, row) in enumerate(tiles):
        y = r * (h + pad)
        d.text((8, y + 8), label, fill=(240, 240, 240))
        for c, (img, f) in enumerate(row):
            strip.paste(img, (c * w, y + pad))
            d.text((c * w + w - 90, y + 8), f"frame {f}", fill=(200, 200, 200))
    dest = ROOT / "docs" / "img" / "blend_strip.png"
    strip.save(dest, optimize=True)
    print(f"wrote {dest} ({strip.size[0]}x{strip.size[1]})")


if __name__ == "__main__":
    main()
