"""Evaluate the foot-plant methods against the OLDER hand labels, for comparison; prints the
comparison table of docs/footplants.md.

    python tests/data/labels/evaluate.py [--dir FOLDER]

The ground truth is now the gait labels (``gait/``, scored by ``gait/evaluate.py``).  The
labels here are those of ``viewer/`` (contacts judged by eye under the old 5 mm rule, the ball
as the toe point: their bounds differ from the gait definition's by definition); ``--dir``
evaluates another folder (``tests/data/labels``: the oldest labels, read off the detector's
signals).  Each file of the folder is also compared with the label of
the same motion in the other set (how far the two sets of labels are apart).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import mocapviewer
from mocapviewer.analysis import footplants as fp

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent.parent
SHARED = ROOT.parent / "shared" / "data" / "cmu"
KIND = {"35_17": "run/jog", "07_01": "walk", "35_01": "walk", "16_11": "walk (veer left)", "09_01": "run",
        "137_16": "stylized walk (drunk)", "137_33": "stylized walk (old man)"}


def amc_of(L):
    f = L["file"]
    return SHARED.parent / f[len("shared:"):] if f.startswith("shared:") else ROOT / f


def _resolve(rel):
    return SHARED.parent / rel[len("shared:"):] if rel.startswith("shared:") else ROOT / rel


def subject_asf(L):
    amc = amc_of(L)
    asf = amc.with_name(L["file"].split("/")[-1].split("_")[0] + ".asf")
    return asf if asf.exists() else ROOT / "assets" / asf.name


def row(name, L, m, method):
    try:
        d = fp.detect_footplants(m, method)
    except fp.KneeNotApplicable as exc:
        return f"| {name} | {method} | n/a: {exc} | | | |"
    r = fp.compare(d, L)
    used = f" ({d['method']})" if method == "auto" else ""
    return f"| {name} | {method}{used} | {r['mean']:.2f} | {r['max']} | {r['missed']} | {r['extra']} |"


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", default=str(HERE / "viewer"))
    folder = Path(ap.parse_args(argv).dir).resolve()
    names = [p.stem for p in sorted(folder.glob("*.json"))]
    print("| motion | method | mean bound error (frames) | max | missed | extra |")
    print("|---|---|---|---|---|---|")
    for n in names:
        L = json.loads((folder / f"{n}.json").read_text())
        if not amc_of(L).exists():
            print(f"| {n} | (motion not present: {L['file']}) | | | | |")
            continue
        m = mocapviewer.load(subject_asf(L), amc_of(L))
        for method in ("threshold", "knee", "auto"):
            print(row(f"{n} ({KIND.get(n, '')})", L, m, method))
    print()
    print("Same motions on other subjects' skeletons (auto method):")
    print()
    skels = [("07", ROOT / "assets" / "07.asf"), ("35", ROOT / "tests" / "data" / "35.asf"),
             ("16", ROOT / "tests" / "data" / "16.asf"), ("137", ROOT / "assets" / "137.asf"),
             ("12", SHARED / "12" / "12.asf"), ("02", SHARED / "02" / "02.asf")]
    skels = [(k, p) for k, p in skels if p.exists()]
    print("| motion | " + " | ".join(f"on {k}.asf" for k, _ in skels) + " |")
    print("|---|" + "---|" * len(skels))
    for n in names:
        L = json.loads((folder / f"{n}.json").read_text())
        if not amc_of(L).exists():
            continue
        cells = []
        for _, asf in skels:
            m = mocapviewer.load(asf, amc_of(L))
            r = fp.compare(fp.detect_footplants(m), L)
            cells.append(f"{r['mean']:.2f} / {r['max']} / {r['missed']} / {r['extra']}")
        print(f"| {n} | " + " | ".join(cells) + " |")
    print()
    print("(cells: mean / max bound error in frames / missed / extra)")
    rdir = folder / "retarget"
    if rdir.exists():
        print()
        print("Retargeted motions against labels judged on that skeleton (retarget/):")
        print()
        print("| motion | method | mean bound error (frames) | max | missed | extra |")
        print("|---|---|---|---|---|---|")
        for f in sorted(rdir.glob("*.json")):
            L = json.loads(f.read_text())
            asf = _resolve(L["asf"])
            if not asf.exists() or not amc_of(L).exists():
                print(f"| {f.stem} | (not present) | | | | |")
                continue
            m = mocapviewer.load(asf, amc_of(L))
            print(row(f.stem, L, m, "auto"))
    other_dir = HERE if folder != HERE else HERE / "viewer"
    if True:
        print()
        print(f"These labels against the labels of the same motion in {other_dir.relative_to(HERE.parent)}/ "
              "(as if those were detected):")
        print()
        print("| motion | mean | max | missed | extra |")
        print("|---|---|---|---|---|")
        for n in names:
            other = other_dir / f"{n}.json"
            if other.exists():
                L = json.loads((folder / f"{n}.json").read_text())
                r = fp.compare(json.loads(other.read_text()), L)
                print(f"| {n} | {r['mean']:.2f} | {r['max']} | {r['missed']} | {r['extra']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
