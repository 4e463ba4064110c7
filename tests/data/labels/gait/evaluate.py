"""Evaluate the gait events of the foot-plant methods against the gait labels of this folder
(tests/data/labels/gait/README.md); prints the markdown tables of docs/footplants.md.

    python tests/data/labels/gait/evaluate.py [--json]

Then the takes labelled twice (``second/``: the same take by another labeller, who saw
neither the first labels nor the detector): each labeller against the other, and the
threshold method against each.

Per take and method: per event kind (heel strike, toe strike, heel off, ball off, toe off)
the mean and maximum bound error in frames over the matched steps, and the events missed
(labelled, not detected) and extra (detected, not labelled); steps are matched per foot by
overlap.  The four interval lists are also scored as a whole (``footplants.compare``).
Takes played on another subject's skeleton (``07_01_on_12.json``) are read on that skeleton.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import mocapviewer
from mocapviewer.analysis import footplants as fp
from mocapviewer.analysis import gait

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]
KIND = {"07_01": "walk", "35_01": "walk", "16_11": "walk (veer left)", "09_01": "run", "35_17": "run/jog",
        "137_16": "stylized walk (drunk)", "137_33": "stylized walk (old man)", "07_12": "brisk walk"}
METHODS = ("threshold", "knee")
SHOWN = ("heel_strike", "toe_strike", "heel_off", "ball_off", "toe_off")


def _path(rel: str) -> Path:
    if rel.startswith("shared:"):
        return ROOT.parent / "shared" / "data" / rel[len("shared:"):]
    return (ROOT / rel).resolve()


def label_files():
    return sorted(p for p in HERE.glob("*.json"))


def load(L):
    return mocapviewer.load(_path(L["asf"]), _path(L["file"]))


def evaluate(L, m, method: str) -> dict:
    """{"events": compare_events, "intervals": footplants.compare, "method"} of one method."""
    d = fp.detect_footplants(m, method)
    ev = gait.compare_events(d["steps"], L["events"], m.n_frames, segment=L.get("segment"))
    return {"events": ev, "intervals": fp.compare(d, L), "method": d["method"]}


def _cell(r):
    return f"{r['mean']:.2f} / {r['max']} / {r['missed']} / {r['extra']}"


def main(argv=None):
    as_json = "--json" in (argv if argv is not None else sys.argv[1:])
    rows, out = [], {}
    for f in label_files():
        L = json.loads(f.read_text())
        try:
            m = load(L)
        except FileNotFoundError:
            rows.append(f"| {f.stem} | (motion not present: {L['file']}) |" + " |" * (len(SHOWN) + 1))
            continue
        for method in METHODS:
            try:
                r = evaluate(L, m, method)
            except fp.KneeNotApplicable as exc:
                rows.append(f"| {f.stem} | {method}: n/a ({exc}) |" + " |" * (len(SHOWN) + 1))
                continue
            out[f"{f.stem}/{method}"] = r
            ev = r["events"]
            kind = KIND.get(f.stem.split("_on_")[0], "")
            kind = kind + (f", on {f.stem.split('_on_')[1]}.asf" if "_on_" in f.stem else "")
            rows.append(f"| {f.stem} ({kind}) | {method} | " + " | ".join(_cell(ev[k]) for k in SHOWN)
                        + f" | {ev['steps']['missed']} / {ev['steps']['extra']} | {_cell(r['intervals'])} |")
    if as_json:
        print(json.dumps(out, indent=1))
        return 0
    print("| take | method | " + " | ".join(k.replace("_", " ") for k in SHOWN) + " | steps missed / extra | intervals |")
    print("|---|---|" + "---|" * (len(SHOWN) + 2))
    print("\n".join(rows))
    print()
    print("(cells: mean / max bound error in frames / missed / extra)")
    print()
    print(agreement_table())
    return 0


def agreement(L1: dict, L2: dict, m) -> dict:
    """Two labellers' labels of one take, and the threshold method, each against each:
    {"labels": second vs first, "first": detector vs first, "second": detector vs second},
    each {"events": compare_events, "intervals": footplants.compare}, over the frames both
    labelled."""
    seg = [max(L1["segment"][0], L2["segment"][0]), min(L1["segment"][1], L2["segment"][1])]
    d = fp.detect_footplants(m, "threshold")

    def vs(steps, plants, L):
        return {"events": gait.compare_events(steps, L["events"], m.n_frames, segment=seg),
                "intervals": fp.compare(plants, L, segment=seg)}
    return {"labels": vs(L2["events"], L2, L1), "first": vs(d["steps"], d, L1), "second": vs(d["steps"], d, L2)}


AGAIN = ("second", "third")  # folders of takes labelled again, each by another labeller


def again_files():
    """(folder, label file) of every take labelled again, folder by folder."""
    return [(d, f) for d in AGAIN for f in sorted((HERE / d).glob("*.json"))]


def agreement_table() -> str:
    """The markdown table of the takes labelled again (``second/``, ``third/``), each against
    the first labels."""
    rows = ["| take | compared | " + " | ".join(k.replace("_", " ") for k in SHOWN) + " | intervals |",
            "|---|---|" + "---|" * (len(SHOWN) + 1)]
    for _, f in again_files():
        L2 = json.loads(f.read_text())
        L1 = json.loads((HERE / f.name).read_text())
        try:
            m = load(L1)
        except FileNotFoundError:
            continue
        a, b = L1["labeller"], L2["labeller"]
        r = agreement(L1, L2, m)
        for key, what in (("labels", f"labeller {b} vs {a}"), ("first", f"threshold vs {a}"), ("second", f"threshold vs {b}")):
            ev = r[key]["events"]
            rows.append(f"| {f.stem} | {what} | " + " | ".join(_cell(ev[k]) for k in SHOWN) + f" | {_cell(r[key]['intervals'])} |")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
