"""The console panel: input line with history (kept across runs) and tab completion, scrollback
(plain results, red errors).  Every line goes through ``app.run`` -> ``console.run_line``.

The input keeps the keyboard after Enter (ImGui's EnterKeepActive), so the keys typed right
after it, even between two slow frames, go to the next line: ImGui queues every key event and
the input, still active, reads them from that queue.  The scrollback follows the newest line
while it is at the bottom; after a command whose answer is taller than the view, it shows the
answer's start; lines that arrive while the user reads further up never move the view.  Lines
wider than the scrollback wrap at blanks (the console sits in the narrow column by default)."""
from __future__ import annotations

import glob
import os
import re
import shlex
import textwrap

from ..console.registry import ALIASES, COMMANDS
from ..core.bodyparts import BODY_PARTS
from ..core.bodyparts import PLANT_PARTS
from . import config

MAX_SCROLLBACK = 2000
CONSOLE_SPACING = 1.0  # pixels between scrollback lines
CONSOLE_PAD = 4.0  # the scrollback's padding


class ConsoleState:
    def __init__(self, history: list[str] | None = None):
        self.lines: list[tuple[str, str]] = []  # (text, kind: cmd | out | err | info)
        self.input = ""
        self.history: list[str] = list(history or [])
        self.hist_pos: int | None = None
        self.anchor: int | None = None  # a command's echo line, to show at the top if its answer is long
        self.at_bottom = True  # the view was at the newest line when last drawn
        self.submitted = False  # Enter ran the input's line: clear it unless new keys replaced it
        self.ran = False  # a line ran from the input and nothing was typed since (the pointer may take the keys back)
        self.focus_input = False
        self.visible_lines = 0  # lines the scrollback shows at once (last drawn)
        self.drawn = 0  # rows there were when last drawn
        self.wrapped: list[tuple[str, str]] = []  # the lines wrapped to the scrollback's width
        self.row_of: list[int] = []  # each line's first row
        self._wrap = (0.0, None)  # (width, first line) the rows were made for

    def add(self, text: str, kind: str = "out") -> None:
        for ln in str(text).splitlines() or [""]:
            self.lines.append((ln, kind))
        if len(self.lines) > MAX_SCROLLBACK:
            cut = len(self.lines) - MAX_SCROLLBACK
            del self.lines[:cut]
            self.anchor = None if self.anchor is None or self.anchor < cut else self.anchor - cut

    def add_command(self, line: str) -> None:
        """Echo a command: its answer, added next, is shown from this line on."""
        self.anchor = len(self.lines)
        self.add("> " + line.strip(), "cmd")

    def rows(self, cols: int) -> tuple[list[tuple[str, str]], list[int]]:
        """The scrollback as rows of at most ``cols`` characters (the console's font is
        monospace) and each line's first row; new lines are wrapped as they come, all of them
        again when the width changes or old lines left."""
        first = self.lines[0] if self.lines else None  # (held: `is` tells it from an equal line)
        if self._wrap[0] != cols or self._wrap[1] is not first or len(self.row_of) > len(self.lines):
            self.wrapped, self.row_of, self._wrap = [], [], (cols, first)
        for text, kind in self.lines[len(self.row_of):]:
            self.row_of.append(len(self.wrapped))
            self.wrapped.extend((r, kind) for r in wrap_line(text, cols))
        return self.wrapped, self.row_of

    def remember(self, line: str) -> None:
        if line.strip() and (not self.history or self.history[-1] != line):
            self.history.append(line)
            config.append_history(line)
        self.hist_pos = None

    def history_step(self, direction: int) -> str | None:
        """direction -1 = older (up), +1 = newer (down); returns the text to show."""
        if not self.history:
            return None
        if self.hist_pos is None:
            if direction > 0:
                return None
            self.hist_pos = len(self.history) - 1
        else:
            self.hist_pos += direction
            if self.hist_pos >= len(self.history):
                self.hist_pos = None
                return ""
            self.hist_pos = max(0, self.hist_pos)
        return self.history[self.hist_pos]


_FIRST_COLUMN = re.compile(r"\s*\S+\s{2,}(?=\S)")  # "name    what it does", as help lists commands


def wrap_line(text: str, cols: int) -> list[str]:
    """A line as rows of at most ``cols`` characters, broken at blanks (a word longer than a
    row where it must; textwrap), the rows after the first indented under the text after a
    first column when that column takes less than half the row, else two blanks more than the
    line; a first column too wide for that gets a row of its own, the rest indented under it."""
    if len(text) <= cols:
        return [text]
    first = _FIRST_COLUMN.match(text)
    if first and len(first.group()) >= cols / 2:
        return [first.group().rstrip()] + wrap_line("    " + text[first.end():], cols)
    indent = " " * len(first.group()) if first else text[: len(text) - len(text.lstrip())] + "  "
    return textwrap.wrap(text, cols, subsequent_indent=indent, replace_whitespace=False) or [text[:cols]]


# ------------------------------------------------------------------ completion
def _keywords_part() -> list[str]:
    return sorted(set(BODY_PARTS) | set(PLANT_PARTS))


def candidates(store, tokens: list[str], index: int, prefix: str) -> list[str]:
    """Completion candidates for token ``index`` of a line (0 = the command name)."""
    if index == 0:
        return sorted(n for n in set(COMMANDS) | set(ALIASES) if n.startswith(prefix))
    cmd = COMMANDS.get(ALIASES.get(tokens[0], tokens[0])) if tokens else None
    kinds = cmd.complete if cmd else ()
    kind = kinds[index - 1] if index - 1 < len(kinds) else None
    motions = list(store.motions)
    if kind == "file":
        pat = os.path.expanduser(prefix) + "*"
        out = []
        for p in sorted(glob.glob(pat))[:200]:
            out.append(p + ("/" if os.path.isdir(p) else ""))
        return out
    pool: list[str] = []
    if kind in (None, "", "motion"):
        pool += motions
    if kind in (None, "", "joint", "dof"):
        # joints of the motion named earlier on the line, else of the selected one
        ent = None
        for t in tokens[1:index]:
            if t in store.motions:
                ent = store.motions[t]
        if ent is None and store.selected in store.motions:
            ent = store.motions[store.selected]
        if ent is not None:
            if kind == "dof":
                pool += ["rx", "ry", "rz", "tx", "ty", "tz", "l"]
            else:
                pool += list(ent.motion.joint_names)
    if kind in (None, "", "part"):
        pool += _keywords_part() + [p.upper() for p in BODY_PARTS]
    if kind == "averaged":
        pool += [str(i) for i in store.averaged] + [e.name for e in store.averaged.values()]
    if kind == "scope":
        pool += ["all", "selected"]
    seen, out = set(), []
    for p in pool:
        if p.startswith(prefix) and p not in seen:
            seen.add(p)
            out.append(p)
    return out


def complete_line(store, text: str) -> tuple[str, list[str]]:
    """(new text, candidates) for a tab press at the end of ``text``."""
    ends_space = text.endswith(" ") or not text
    tokens = text.split()
    if ends_space:
        index, prefix = len(tokens), ""
    else:
        index, prefix = len(tokens) - 1, tokens[-1]
    cands = candidates(store, tokens, index, prefix)
    if not cands:
        return text, []
    common = os.path.commonprefix(cands)
    head = text[: len(text) - len(prefix)]
    if len(cands) == 1:
        add = "" if cands[0].endswith("/") else " "
        word = cands[0]
        if any(c.isspace() or c in "'\"\\#" for c in word) and not word.endswith("/"):
            word = shlex.quote(word)  # a name with a blank stays one argument
        return head + word + add, cands
    return head + common, cands


# ------------------------------------------------------------------ drawing
_COLORS = {"err": (1.0, 0.42, 0.38, 1.0), "cmd": (0.62, 0.75, 0.95, 1.0), "info": (0.7, 0.7, 0.7, 1.0)}


def _scrollback(st: ConsoleState) -> None:
    from imgui_bundle import imgui
    style = imgui.get_style()
    line_h = imgui.get_text_line_height() + CONSOLE_SPACING
    width = imgui.get_window_width() - 2 * style.window_padding.x - style.scrollbar_size
    rows, row_of = st.rows(max(8, int(width // imgui.calc_text_size("M").x)))  # (M: the widest, if not monospace)
    imgui.push_style_var(imgui.StyleVar_.item_spacing, imgui.ImVec2(style.item_spacing.x, CONSOLE_SPACING))
    clipper = imgui.ListClipper()
    clipper.begin(len(rows), line_h)
    while clipper.step():
        for i in range(clipper.display_start, clipper.display_end):
            text, kind = rows[i]
            if kind in _COLORS:
                imgui.text_colored(imgui.ImVec4(*_COLORS[kind]), text)
            else:
                imgui.text_unformatted(text)
    clipper.end()
    imgui.pop_style_var()
    view_h = imgui.get_window_height() - 2 * style.window_padding.y
    st.visible_lines = int(view_h // line_h)
    if st.anchor is not None:
        top = row_of[st.anchor] if st.anchor < len(row_of) else len(rows)
        long = (len(rows) - top) * line_h > view_h
        if long:
            imgui.set_scroll_y(top * line_h)  # a long answer: from its command line on
        else:
            imgui.set_scroll_here_y(1.0)
        st.anchor = None
        st.at_bottom = not long
    elif st.at_bottom and len(rows) != st.drawn:
        imgui.set_scroll_here_y(1.0)  # new lines while at the bottom: follow them
    else:
        st.at_bottom = imgui.get_scroll_y() >= imgui.get_scroll_max_y() - 1.0
    st.drawn = len(rows)


def draw_console(app) -> None:
    from imgui_bundle import imgui
    font = getattr(app, "mono_font", None)
    if font is not None:
        imgui.push_font(font, font.legacy_size)
    try:
        _draw_console(app)
    finally:
        if font is not None:
            imgui.pop_font()


def _draw_console(app) -> None:
    from imgui_bundle import imgui
    st: ConsoleState = app.console
    foot = imgui.get_frame_height_with_spacing()
    imgui.push_style_var(imgui.StyleVar_.window_padding, imgui.ImVec2(CONSOLE_PAD * 2, CONSOLE_PAD))
    imgui.begin_child("scrollback", imgui.ImVec2(0, -foot), imgui.ChildFlags_.borders)
    _scrollback(st)
    imgui.end_child()
    imgui.pop_style_var()

    def callback(data) -> int:
        try:
            if data.event_flag & imgui.InputTextFlags_.callback_always:
                if st.submitted:  # the line just run, still selected: no key replaced it yet
                    st.submitted = False
                    if data.has_selection() and min(data.selection_start, data.selection_end) == 0 \
                            and max(data.selection_start, data.selection_end) == data.buf_text_len:
                        data.delete_chars(0, data.buf_text_len)
            elif data.event_flag & imgui.InputTextFlags_.callback_history:
                new = st.history_step(-1 if data.event_key == imgui.Key.up_arrow else 1)
                if new is not None:
                    data.delete_chars(0, data.buf_text_len)
                    data.insert_chars(0, new)
            elif data.event_flag & imgui.InputTextFlags_.callback_completion:
                cur = data.buf if isinstance(getattr(data, "buf", None), str) else st.input
                cur = cur[: data.cursor_pos] if isinstance(cur, str) else st.input
                new, cands = complete_line(app.store, cur)
                if len(cands) > 1:
                    st.add("  ".join(cands[:60]) + ("  ..." if len(cands) > 60 else ""), "info")
                if new != cur:
                    data.delete_chars(0, data.buf_text_len)
                    data.insert_chars(0, new)
        except Exception as exc:  # completion must never break typing
            st.add(f"completion: {exc}", "err")
        return 0

    flags = (imgui.InputTextFlags_.enter_returns_true | imgui.InputTextFlags_.callback_history
             | imgui.InputTextFlags_.callback_completion | imgui.InputTextFlags_.callback_always)
    imgui.set_next_item_width(-1)
    if st.focus_input:
        imgui.set_keyboard_focus_here()
        st.focus_input = st.ran = False
    io = imgui.get_io()
    io.config_input_text_enter_keep_active = True  # Enter keeps the console's line active (only this field's)
    entered, text = imgui.input_text("##console_input", st.input, flags, callback)
    io.config_input_text_enter_keep_active = False
    st.ran = st.ran and not text
    if st.ran and imgui.is_item_active() and (io.mouse_delta.x or io.mouse_delta.y) and not io.want_capture_mouse:
        # after a command, the line (empty) lets go of the keys when the pointer moves over the
        # scene: its keys act there; a line being typed, or one just asked for, keeps them
        imgui.internal.clear_active_id()
        st.ran = False
    st.input = text
    if entered:
        line = text.strip()
        st.submitted = True
        if not imgui.is_item_active():  # Enter let go of the keyboard (shift/ctrl+Enter): clear now
            st.input = ""
        if line:
            st.remember(line)
            app.run(line)
            st.ran = True
