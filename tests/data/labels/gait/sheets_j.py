"""Labeller j's close-ups: crop the same box out of every tile of a contact sheet and enlarge it.

    python tests/data/labels/gait/sheets_j.py SHEET OUT X0 Y0 X1 Y1 ZOOM COLS TILE FIRST A B

SHEET is a sheet written by viewer_strips.py or one of the sheets_*.py wrappers with ``--cols
COLS --tile TILE`` (WxH) whose first tile is frame FIRST; the box (X0, Y0)-(X1, Y1) in tile
pixels (e.g. the heel, or the ball and toe tip) is cut out of the tiles of frames A..B, enlarged
ZOOM times (nearest pixel, so a one-pixel lift stays one clear step) and laid out COLS a row,
each labelled with its frame number.  Image processing only: nothing is read from the motion.
"""
import sys

from PIL import Image, ImageDraw


def main(argv):
    sheet, out = argv[0], argv[1]
    x0, y0, x1, y1, z, cols = map(int, argv[2:8])
    tw, th = map(int, argv[8].split("x"))
    first, a, b = map(int, argv[9:12])
    im = Image.open(sheet)
    w, h = (x1 - x0) * z, (y1 - y0) * z
    oc = min(cols, b - a + 1)
    rows = (b - a + oc) // oc
    o = Image.new("RGB", (oc * (w + 3), rows * (h + 3)), (90, 0, 0))
    d = ImageDraw.Draw(o)
    for i, f in enumerate(range(a, b + 1)):
        r, c = divmod(f - first, cols)
        left, top = c * (tw + 2), r * (th + 2)
        tile = im.crop((left + x0, top + y0, left + x1, top + y1)).resize((w, h), Image.NEAREST)
        rr, cc = divmod(i, oc)
        o.paste(tile, (cc * (w + 3), rr * (h + 3)))
        d.text((cc * (w + 3) + 3, rr * (h + 3) + 3), str(f), fill=(255, 255, 0))
    o.save(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
