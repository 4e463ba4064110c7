"""Acclaim Skeleton File (ASF) reading and writing.

Every section (:version :name :units :documentation :root :bonedata :hierarchy) in any
order; root ``order``/``axis``/``position``/``orientation``; per bone ``id name direction
length axis dof limits`` (plus fields such as ``bodymass`` that are kept but unused);
``limits`` with ``inf``; hierarchy lines with several children.  All problems are reported
as ParseError(file, line, what was expected).
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..core.skeleton import ALL_DOFS, ROT_DOFS, Joint, Skeleton
from .atomic import atomic_write_text
from .errors import ParseError, ParseWarning, quote, read_text, split_lines, words
from .limits import MAX_VALUE, value_problem

_AXIS_ORDERS = {"".join(p) for p in
                (("X", "Y", "Z"), ("X", "Z", "Y"), ("Y", "X", "Z"), ("Y", "Z", "X"), ("Z", "X", "Y"), ("Z", "Y", "X"))}
_NUM = re.compile(r"[-+]?(?:inf(?:inity)?|nan|(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)", re.I)
MIN_UNIT, MAX_UNIT = 1e-6, 1e6  # ':units length': file units per ASF length unit
SECTIONS = (":version", ":name", ":units", ":documentation", ":root", ":bonedata", ":hierarchy")


class _Lines:
    """Lines of a file with 1-based numbers, comments stripped, blank lines skipped."""

    def __init__(self, text: str):
        self.items = []
        for no, raw in enumerate(split_lines(text), start=1):
            line = raw.split("#", 1)[0].strip(" \t")
            if line:
                self.items.append((no, line))
        self.pos = 0

    def peek(self):
        return self.items[self.pos] if self.pos < len(self.items) else (None, None)

    def next(self):
        item = self.peek()
        self.pos += 1
        return item


def _floats(path, no, tokens, n, what):
    if len(tokens) != n:
        raise ParseError(path, no, f"{what}: expected {n} numbers, found {len(tokens)}")
    out = []
    for t in tokens:
        try:
            if "_" in t or not t.isascii():  # float() would accept 8_872 and other scripts' digits
                raise ValueError
            v = float(t)
        except ValueError:
            raise ParseError(path, no, f"{what}: expected a number, found {quote(t)}") from None
        problem = value_problem(v)
        if problem:
            raise ParseError(path, no, f"{what}: {problem}, found {quote(t)}")
        out.append(v)
    return np.array(out)


def _axis_order(path, no, tok):
    order = tok.upper()
    if order not in _AXIS_ORDERS:
        raise ParseError(path, no, f"expected an axis order such as XYZ, found {quote(tok)}")
    return order


def read_asf(path) -> tuple[Skeleton, list[ParseWarning]]:
    """Read an ASF file.  Returns the skeleton and the warnings."""
    path = str(path)
    _, text = read_text(path)
    return parse_asf(text, path)


def parse_asf(text: str, path: str = "<asf>") -> tuple[Skeleton, list[ParseWarning]]:
    warnings: list[ParseWarning] = []
    lines = _Lines(text)
    if not lines.items:
        raise ParseError(path, 1, "empty file (expected an ASF skeleton)")
    seen: dict[str, int] = {}
    version, name, doc = "1.10", "", []
    units = {"mass": 1.0, "length": 1.0, "angle": "deg"}
    root = {"order": None, "axis": "XYZ", "position": np.zeros(3), "orientation": np.zeros(3)}
    bones: list[dict] = []
    hierarchy: list[tuple[int, str, list[str]]] = []

    while lines.peek()[0] is not None:
        no, line = lines.next()
        if not line.startswith(":"):
            raise ParseError(path, no, f"expected a section keyword such as :root or :bonedata, found {quote(words(line)[0])}")
        key = words(line)[0]
        rest = line[len(key):].strip(" \t")
        parts = [key]
        key = key.lower()
        if key in seen and key in (":root", ":bonedata", ":hierarchy", ":units"):
            raise ParseError(path, no, f"section {key} appears twice (first at line {seen[key]})")
        seen[key] = no
        if key == ":version":
            version = rest.strip(" \t")
        elif key == ":name":
            name = rest.strip(" \t")
        elif key == ":documentation":
            if rest:
                doc.append(rest)
            while lines.peek()[0] is not None and not lines.peek()[1].startswith(":"):
                doc.append(lines.next()[1])
        elif key == ":units":
            while lines.peek()[0] is not None and not lines.peek()[1].startswith(":"):
                uno, uline = lines.next()
                toks = words(uline)
                if len(toks) != 2:
                    raise ParseError(path, uno, f"expected 'NAME VALUE' in :units, found {quote(uline)}")
                k, v = toks[0].lower(), toks[1]
                if k == "angle":
                    if v.lower() not in ("deg", "rad"):
                        raise ParseError(path, uno, f"expected 'angle deg' or 'angle rad', found {quote(v)}")
                    units["angle"] = v.lower()
                else:
                    val = _floats(path, uno, [v], 1, f"units {k}")[0]
                    if k == "length" and not MIN_UNIT <= val <= MAX_UNIT:
                        raise ParseError(path, uno, f"expected a positive length unit ({MIN_UNIT:g} to {MAX_UNIT:g}), "
                                                    f"found {quote(v)}")
                    units[k] = val
        elif key == ":root":
            while lines.peek()[0] is not None and not lines.peek()[1].startswith(":"):
                rno, rline = lines.next()
                toks = words(rline)
                k = toks[0].lower()
                if k == "order":
                    order = [t.lower() for t in toks[1:]]
                    bad = [t for t in order if t not in ("tx", "ty", "tz", "rx", "ry", "rz")]
                    if bad or len(set(order)) != len(order) or not order:
                        raise ParseError(path, rno, f"expected root order of distinct TX TY TZ RX RY RZ, found {quote(' '.join(toks[1:]))}")
                    root["order"] = tuple(order)
                elif k == "axis":
                    if len(toks) != 2:
                        raise ParseError(path, rno, "expected 'axis ORDER' (e.g. axis XYZ) in :root")
                    root["axis"] = _axis_order(path, rno, toks[1])
                elif k in ("position", "orientation"):
                    root[k] = _floats(path, rno, toks[1:], 3, f"root {k}")
                else:
                    warnings.append(ParseWarning(path, rno, f"unknown root field {quote(toks[0])} ignored"))
            if root["order"] is None:
                raise ParseError(path, no, ":root has no 'order' line (expected e.g. order TX TY TZ RX RY RZ)")
        elif key == ":bonedata":
            _parse_bonedata(path, lines, bones, warnings)
        elif key == ":hierarchy":
            _parse_hierarchy(path, lines, hierarchy, no)
        else:
            warnings.append(ParseWarning(path, no, f"unknown section {quote(parts[0])} skipped"))
            while lines.peek()[0] is not None and not lines.peek()[1].startswith(":"):
                lines.next()

    for req in (":root", ":bonedata", ":hierarchy"):
        if req not in seen:
            raise ParseError(path, None, f"missing section {req}")
    if ":units" not in seen:
        warnings.append(ParseWarning(path, None, "no :units section; assuming length 1, angle deg"))

    rad = units["angle"] == "rad"
    skel = _build(path, version, name, units, "\n".join(doc), root, bones, hierarchy, rad, seen[":hierarchy"])
    return skel, warnings


def _read_limits(path, bno: int, body: str, lines, bone: dict, warnings: list) -> np.ndarray:
    """A bone's ``limits``: one (lo hi) pair per dof, over this line and the next ones; a pair
    that runs high to low (a hand edit's typo: the range meant is clear) read the right way
    round, with a warning naming its line."""
    want = len(bone["dofs"])
    pairs = _limit_pairs(path, bno, body)
    at = [bno] * len(pairs)  # the line of each pair
    while len(pairs) < want and lines.peek()[1] is not None and lines.peek()[1].lstrip(" \t").startswith("("):
        lno, lline = lines.next()
        more = _limit_pairs(path, lno, lline)
        pairs.extend(more)
        at += [lno] * len(more)
    if len(pairs) != want:
        raise ParseError(path, bno, f"expected {want} limit pairs (one per dof), found {len(pairs)}")
    lim = np.array(pairs, float).reshape(-1, 2)
    for r in np.flatnonzero(lim[:, 0] > lim[:, 1]):
        lo, hi = lim[r]
        warnings.append(ParseWarning(path, at[r], f"limits ({lo:g} {hi:g}) of {bone['name'] or 'this bone'} "
                                                  f"{bone['dofs'][r]} run high to low: read as ({hi:g} {lo:g})"))
        lim[r] = hi, lo
    return lim


ONCE = ("id", "name", "direction", "length", "axis", "dof", "limits")  # a bone's lines that come once


def _not_ascii(name: str) -> str:
    """What a bone name with bytes past ASCII is read as, and what it costs (the file's bytes
    are read one character each: the AMC's lines match them byte for byte)."""
    try:
        utf8 = name.encode("latin-1").decode("utf-8")
    except (UnicodeEncodeError, UnicodeDecodeError):
        utf8 = None
    as_utf8 = f" (as UTF-8: {quote(utf8)})" if utf8 and utf8 != name else ""
    return (f"bone name {quote(name)} is not ASCII: read byte by byte{as_utf8}, as the AMC's lines are; "
            "other tools may read it otherwise (rename it)")


def _parse_bonedata(path, lines, bones, warnings):
    while lines.peek()[0] is not None and not lines.peek()[1].startswith(":"):
        no, line = lines.next()
        if line.lower() != "begin":
            raise ParseError(path, no, f"expected 'begin' of a bone in :bonedata, found {quote(line)}")
        bone = {"line": no, "dofs": (), "limits": None, "axis": np.zeros(3), "axis_order": "XYZ",
                "direction": None, "length": None, "name": None, "id": None, "extra": {}}
        seen = {}
        while True:
            bno, bline = lines.next()
            if bno is None:
                raise ParseError(path, no, "bone has no 'end' (file ended inside it)")
            if bline.startswith(":"):
                raise ParseError(path, bno, f"expected 'end' of the bone begun at line {no}, found {quote(words(bline)[0])}")
            toks = words(bline)
            k = toks[0].lower()
            if k == "end":
                break
            if k == "begin":
                raise ParseError(path, bno, f"expected 'end' of the bone begun at line {no}, found 'begin'")
            if k in ONCE:
                if k in seen:
                    raise ParseError(path, bno, f"a second '{k}' line in the bone begun at line {no} "
                                                f"(the first at line {seen[k]})")
                seen[k] = bno
            elif k.startswith("("):
                raise ParseError(path, bno, f"more limits than dofs in the bone begun at line {no}")
            if k == "id":
                bone["id"] = toks[1] if len(toks) > 1 else None
            elif k == "name":
                if len(toks) != 2:
                    raise ParseError(path, bno, "expected 'name NAME' (one word)")
                bone["name"] = toks[1]
                if not toks[1].isascii():
                    warnings.append(ParseWarning(path, bno, _not_ascii(toks[1])))
            elif k == "direction":
                d = _floats(path, bno, toks[1:], 3, "direction")
                bone["direction"] = d
            elif k == "length":
                ln = _floats(path, bno, toks[1:], 1, "length")[0]
                if ln < 0:
                    raise ParseError(path, bno, f"expected a non-negative bone length, found {toks[1]}")
                bone["length"] = ln
            elif k == "axis":
                if len(toks) != 5:
                    raise ParseError(path, bno, "expected 'axis A B C ORDER' (three angles and an order like XYZ)")
                bone["axis"] = _floats(path, bno, toks[1:4], 3, "axis")
                bone["axis_order"] = _axis_order(path, bno, toks[4])
            elif k == "dof":
                dofs = tuple(t.lower() for t in toks[1:])
                bad = [t for t in dofs if t not in ALL_DOFS]
                if bad:
                    raise ParseError(path, bno, f"expected dofs among rx ry rz tx ty tz l, found {quote(bad[0])}")
                if len(set(dofs)) != len(dofs):
                    raise ParseError(path, bno, "a dof is listed twice")
                bone["dofs"] = dofs
            elif k == "limits":
                bone["limits"] = _read_limits(path, bno, bline[len(toks[0]):], lines, bone, warnings)
            else:
                bone["extra"][toks[0]] = " ".join(toks[1:])
        for f in ("name", "direction", "length"):
            if bone[f] is None:
                raise ParseError(path, no, f"bone has no '{f}' line")
        bone["direction_file"] = bone["direction"]
        n = np.linalg.norm(bone["direction"])
        if n > 0:
            bone["direction"] = bone["direction"] / n
        elif bone["length"] > 0:
            raise ParseError(path, no, f"bone {quote(bone['name'])}: direction is the zero vector but length > 0")
        bones.append(bone)


def _limit_pairs(path, no, text):
    pairs = re.findall(r"\(([^()]*)\)", text)
    out = []
    for p in pairs:
        toks = words(p.replace(",", " "))
        if len(toks) != 2:
            raise ParseError(path, no, f"expected a limit pair '(LOW HIGH)', found {quote('(' + p + ')')}")
        vals = []
        for t in toks:
            try:
                if "_" in t or not t.isascii():
                    raise ValueError
                v = float(t)
            except ValueError:
                raise ParseError(path, no, f"expected a number or inf in limits, found {quote(t)}") from None
            if math.isnan(v) or (math.isfinite(v) and value_problem(v)):
                raise ParseError(path, no, f"expected a number within ±{MAX_VALUE:g} or inf in limits, found {quote(t)}")
            vals.append(v)
        out.append(vals)
    if not pairs:
        raise ParseError(path, no, "expected limit pairs like (-10.0 170.0)")
    return out


def _parse_hierarchy(path, lines, hierarchy, sec_no):
    no, line = lines.next()
    if no is None or line.lower() != "begin":
        raise ParseError(path, no or sec_no, "expected 'begin' after :hierarchy")
    while True:
        hno, hline = lines.next()
        if hno is None:
            raise ParseError(path, no, ":hierarchy has no 'end'")
        if hline.lower() == "end":
            break
        if hline.startswith(":"):
            raise ParseError(path, hno, "expected 'end' of :hierarchy")
        toks = words(hline)
        if len(toks) < 2:
            raise ParseError(path, hno, f"expected 'PARENT CHILD [CHILD ...]', found {quote(hline)}")
        hierarchy.append((hno, toks[0], toks[1:]))


def _build(path, version, name, units, doc, root, bones, hierarchy, rad, hier_no):
    by_name = {}
    for b in bones:
        if b["name"] in by_name or b["name"] == "root":
            raise ParseError(path, b["line"], f"bone name {quote(b['name'])} is used twice")
        by_name[b["name"]] = b
    parent_of: dict[str, tuple[str, int]] = {}
    children: dict[str, list[str]] = {"root": []}
    for hno, par, kids in hierarchy:
        if par != "root" and par not in by_name:
            raise ParseError(path, hno, f"unknown bone {quote(par)} in :hierarchy (expected a bone from :bonedata)")
        for k in kids:
            if k not in by_name:
                raise ParseError(path, hno, f"unknown bone {quote(k)} in :hierarchy (expected a bone from :bonedata)")
            if k in parent_of:
                raise ParseError(path, hno, f"bone {quote(k)} has two parents ({quote(parent_of[k][0])} at line {parent_of[k][1]} and {quote(par)})")
            parent_of[k] = (par, hno)
            children.setdefault(par, []).append(k)
    # cycles: walk up from every bone, each bone once (a long chain costs its length, not its square)
    reaches_root = {"root": True}
    for b in bones:
        trail, on_trail, cur = [], set(), b["name"]
        while cur not in reaches_root:
            if cur in on_trail:
                raise ParseError(path, parent_of[b["name"]][1], f"cycle in the hierarchy through {quote(b['name'])}")
            trail.append(cur)
            on_trail.add(cur)
            if cur not in parent_of:
                reaches_root[cur] = False
                break
            cur = parent_of[cur][0]
        ok = reaches_root[cur]
        reaches_root.update((n, ok) for n in trail)
        if not ok:
            raise ParseError(path, hier_no, f"bone {quote(b['name'])} is not connected to the root in :hierarchy")
    # Topological order: breadth first from the root, keeping the :bonedata order among siblings
    # at each level as far as possible (a DFS in hierarchy order would also do; BFS keeps parents first).
    order_in_file = {b["name"]: i for i, b in enumerate(bones)}
    topo = []
    frontier = ["root"]
    while frontier:
        nxt = []
        for p in frontier:
            kids = sorted(children.get(p, []), key=order_in_file.get)
            nxt.extend(kids)
        topo.extend(nxt)
        frontier = nxt
    # Prefer the plain file order when it is already topological (CMU files are).
    file_order = [b["name"] for b in bones]
    pos_in = {n: i for i, n in enumerate(file_order)}
    if all(parent_of[n][0] == "root" or pos_in[parent_of[n][0]] < pos_in[n] for n in file_order):
        topo = file_order
    index = {"root": 0}
    for i, n in enumerate(topo, start=1):
        index[n] = i
    ang = (lambda a: np.degrees(a)) if rad else (lambda a: a)
    root_j = Joint(name="root", parent=-1, dofs=root["order"], axis=np.zeros(3), axis_order=root["axis"],
                   limits=np.zeros((0, 2)))
    joints = [root_j]
    for n in topo:
        b = by_name[n]
        lim = b["limits"]
        if lim is None:
            lim = np.zeros((0, 2))
        elif rad:
            lim = lim.copy()
            for r, d in enumerate(b["dofs"]):
                if d in ROT_DOFS:
                    lim[r] = np.degrees(lim[r])
        joints.append(Joint(name=n, parent=index[parent_of[n][0]], dofs=b["dofs"], direction=b["direction"],
                            length=b["length"], axis=ang(b["axis"]), axis_order=b["axis_order"], limits=lim,
                            bone_id=b["id"], extra=b["extra"], direction_file=b["direction_file"]))
    skel = Skeleton(joints, name=name, units=units, version=version, documentation=doc,
                    root_position=root["position"], root_orientation=ang(root["orientation"]),
                    source=path, angle_unit=units["angle"])
    return skel


def _fmt(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


def format_asf(skel: Skeleton) -> str:
    """ASF text for a skeleton (angles in degrees, lengths in the skeleton's units)."""
    out = ["# ASF written by mocapviewer", f":version {skel.version}"]
    out.append(f":name {skel.name or 'mocapviewer'}")
    out.append(":units")
    for k, v in skel.units.items():
        if k == "angle":
            out.append("  angle deg")
        else:
            out.append(f"  {k} {_fmt(v)}")
    out.append(":documentation")
    for d in (skel.documentation or "").splitlines():
        out.append(f"  {d}")
    root = skel.joints[0]
    out.append(":root")
    out.append("  order " + " ".join(d.upper() for d in root.dofs))
    out.append(f"  axis {root.axis_order}")
    out.append("  position " + " ".join(_fmt(v) for v in skel.root_position))
    out.append("  orientation " + " ".join(_fmt(v) for v in skel.root_orientation))
    out.append(":bonedata")
    for i, j in enumerate(skel.joints[1:], start=1):
        out.append("  begin")
        out.append(f"    id {j.bone_id if j.bone_id is not None else i}")
        out.append(f"    name {j.name}")
        d = j.direction if j.direction_file is None else j.direction_file
        out.append("    direction " + " ".join(_fmt(v) for v in d))
        out.append(f"    length {_fmt(j.length)}")
        out.append("    axis " + " ".join(_fmt(v) for v in j.axis) + f" {j.axis_order}")
        for k, v in j.extra.items():
            out.append(f"    {k} {v}")
        if j.dofs:
            out.append("    dof " + " ".join(j.dofs))
            if len(j.limits):
                pairs = [f"({_fmt(lo)} {_fmt(hi)})" for lo, hi in j.limits]
                out.append("    limits " + pairs[0])
                out.extend("           " + p for p in pairs[1:])
        out.append("  end")
    out.append(":hierarchy")
    out.append("  begin")
    for i in range(skel.n_joints):
        kids = skel.children(i)
        if kids:
            out.append("    " + " ".join([skel.joints[i].name] + [skel.joints[k].name for k in kids]))
    out.append("  end")
    return "\n".join(out) + "\n"


def write_asf(skel: Skeleton, path, *, protect: tuple = (), overwrite_source: bool = False) -> Path:
    """Write the skeleton as ASF atomically; never over its own source or ``protect`` unless asked."""
    protect = tuple(protect) + ((skel.source,) if skel.source else ())
    return atomic_write_text(path, format_asf(skel), protect=protect, overwrite_source=overwrite_source)


def holds_skeleton(path, skel: Skeleton) -> bool:
    """Whether the ASF file at ``path`` reads as ``skel`` (the same bones, axes, limits, units
    and name, however the file lays them out); False where it is missing or does not read."""
    try:
        other, _ = read_asf(path)
    except (OSError, ParseError):
        return False
    return format_asf(other) == format_asf(skel)
