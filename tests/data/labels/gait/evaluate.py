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

import numpy as np

import mocapviewer
from mocapviewer.analysis import footplants as fp
from mocapviewer.analysis import gait

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]
KIND = {"07_01": "walk", "35_01": "walk", "16_11": "walk (veer left)", "09_01": "run", "35_17": "run/jog", "49_04": "run, leap",
        "137_16": "stylized walk (drunk)", "137_33": "stylized walk (old man)", "07_12": "brisk walk",
        "135_06": "kata (martial-arts walk)"}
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
    table = consensus_table()
    if table.count("\n") > 1:
        print()
        print(table)
        print()
        print("(cells: the detector's mean distance to the labellers' median (to the mean of the other labellers, "
              "as each labeller is from the others / a labeller's mean distance to the others; events))")
    return 0


def within(events: dict, seg) -> dict:
    """Labelled steps inside ``seg`` ([a, b]): the steps with an event in it, their events
    outside it null (a labeller who read only part of a take says nothing beyond it)."""
    a, b = seg
    out = {}
    for side, steps in events.items():
        kept = [{k: (v if not isinstance(v, int) or a <= v <= b else None) for k, v in st.items()} for st in steps
                if any(isinstance(st.get(k), int) and a <= st[k] <= b for k in SHOWN)]
        out[side] = kept
    return out


def agreement(L1: dict, L2: dict, m) -> dict:
    """Two labellers' labels of one take, and the threshold method, each against each:
    {"labels": second vs first, "first": detector vs first, "second": detector vs second},
    each {"events": compare_events, "intervals": footplants.compare}, over the frames both
    labelled."""
    seg = [max(L1["segment"][0], L2["segment"][0]), min(L1["segment"][1], L2["segment"][1])]
    d = fp.detect_footplants(m, "threshold")
    n = seg[1] + 1  # a step the segment cuts ends there

    def vs(steps, plants, L):
        return {"events": gait.compare_events(steps, within(L["events"], seg), n, segment=seg),
                "intervals": fp.compare(plants, L, segment=seg)}
    return {"labels": vs(within(L2["events"], seg), L2, L1), "first": vs(d["steps"], d, L1),
            "second": vs(d["steps"], d, L2)}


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


KINDS4 = ("heel_strike", "toe_strike", "heel_off", "toe_off")  # the four event kinds


def _aligned(Ls: list, steps: list, seg) -> list:
    """Per side, per step of the first labels inside ``seg``: (each labeller's event dict or
    None where that labeller has no matching step, the detector's or None)."""
    out = []
    n = seg[1] + 1  # a step the segment cuts ends there
    evs_all = [within(L["events"], seg) for L in Ls]
    for side in ("left", "right"):
        ref = evs_all[0][side]
        maps = [dict(gait.match_steps(ref, E[side], n)) for E in evs_all[1:]]
        det = dict(gait.match_steps(ref, steps[side], n))
        for i, st in enumerate(ref):
            evs = [st] + [E[side][mp[i]] if i in mp else None for E, mp in zip(evs_all[1:], maps)]
            out.append((evs, steps[side][det[i]] if i in det else None))
    return out


def consensus(Ls: list, m) -> dict:
    """Three or more labellers of one take and the threshold method, per event kind over the
    frames all labelled: {"detector": mean |detector - median of the labellers|, "labellers":
    mean over the labellers of |labeller - mean of the others| (how far one careful labeller
    is from the rest), "detector_loo": mean |detector - mean of the same others|, "n": events}.
    An event counts where every labeller and the detector have it (the per-labeller tables
    count the missed ones); "all": the four kinds' events pooled."""
    seg = [max(L["segment"][0] for L in Ls), min(L["segment"][1] for L in Ls)]
    d = fp.detect_footplants(m, "threshold")
    out = {}
    pooled = {"detector": [], "labellers": [], "detector_loo": []}
    for k in KINDS4:
        det, lab, loo = [], [], []
        for evs, ds in _aligned(Ls, d["steps"], seg):
            vals = [e[k] if e is not None else None for e in evs]
            if None in vals or ds is None or ds[k] is None or not all(seg[0] <= v <= seg[1] for v in vals):
                continue
            det.append(abs(ds[k] - float(np.median(vals))))
            for x in range(len(vals)):
                rest = float(np.mean(vals[:x] + vals[x + 1:]))
                lab.append(abs(vals[x] - rest))
                loo.append(abs(ds[k] - rest))
        out[k] = _means(det, lab, loo)
        for key, v in zip(pooled, (det, lab, loo)):
            pooled[key] += v
    out["all"] = _means(*pooled.values())
    return out


def _means(det, lab, loo) -> dict:
    return {"detector": float(np.mean(det)) if det else None, "labellers": float(np.mean(lab)) if lab else None,
            "detector_loo": float(np.mean(loo)) if loo else None, "n": len(det)}


def _f(v) -> str:
    return "--" if v is None else f"{v:.2f}"


def consensus_table() -> str:
    """The markdown table of the takes labelled three times (first, ``second/``, ``third/``)."""
    rows = ["| take | labellers | " + " | ".join(k.replace("_", " ") for k in KINDS4) + " | the four pooled |",
            "|---|---|" + "---|" * (len(KINDS4) + 1)]
    for f in sorted((HERE / AGAIN[-1]).glob("*.json")):
        files = [HERE / f.name] + [HERE / d / f.name for d in AGAIN]
        if not all(p.exists() for p in files):
            continue
        Ls = [json.loads(p.read_text()) for p in files]
        try:
            m = load(Ls[0])
        except FileNotFoundError:
            continue
        r = consensus(Ls, m)
        who = ", ".join(L["labeller"] for L in Ls)
        rows.append(f"| {f.stem} | {who} | " + " | ".join(
            f"{_f(r[k]['detector'])} ({_f(r[k]['detector_loo'])} / {_f(r[k]['labellers'])}; {r[k]['n']})"
            for k in KINDS4 + ("all",)) + " |")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
