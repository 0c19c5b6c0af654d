"""Markdown of content/ to HTML, with dollar math and solver placeholders.

Inline ``$q_1$`` and display ``$$ ... $$`` are typed TeX for symbols and for
the exam's given equations, converted to MathML by latex2mathml. Results
never appear as typed TeX: they come from placeholders such as
``{{math:model.M}}``, resolved by ``app.page.placeholders`` from the solvers.
An unresolved placeholder raises PlaceholderError when the page is rendered.
"""

import re
from collections.abc import Callable

from markdown_it import MarkdownIt
from markdown_it.rules_block import StateBlock
from markdown_it.rules_inline import StateInline

from app.page.spoken import mathml

PLACEHOLDER = re.compile(r"\{\{([a-z]+):([A-Za-z0-9_.]+)\}\}")
# A block on a line of its own: one placeholder or one $$...$$, then an optional equation number "(N)".
BLOCK_LINE = re.compile(r"^(?:\{\{([a-z]+):([A-Za-z0-9_.]+)\}\}|\$\$(.+?)\$\$)\s*(?:\((\d[\d–-]*)\))?\s*$")

Resolver = Callable[[str, str, bool], str]


class PlaceholderError(LookupError):
    """A placeholder in content/ that no solver provides."""


def _inline_math(state: StateInline, silent: bool) -> bool:
    """``$...$`` on one line: inline math (no spaces just inside the dollars, like TeX)."""
    src, start = state.src, state.pos
    if src[start] != "$" or src.startswith("$$", start):
        return False
    end = src.find("$", start + 1)
    if end < 0 or end == start + 1 or "\n" in src[start:end]:
        return False
    if not silent:
        token = state.push("math_inline", "math", 0)
        token.content = src[start + 1 : end]
    state.pos = end + 1
    return True


def _inline_placeholder(state: StateInline, silent: bool) -> bool:
    """``{{kind:key}}`` inside a paragraph: resolved inline."""
    if not state.src.startswith("{{", state.pos):
        return False
    found = PLACEHOLDER.match(state.src, state.pos)
    if not found:
        return False
    if not silent:
        token = state.push("placeholder_inline", "", 0)
        token.meta = {"kind": found.group(1), "key": found.group(2)}
    state.pos = found.end()
    return True


# markdown-it calls a block rule with (state, start_line, end_line, silent).
def _block(state: StateBlock, start_line: int, end_line: int, silent: bool) -> bool:  # noqa: ARG001
    """A line holding only a placeholder or ``$$...$$``: a displayed block, optionally numbered."""
    begin = state.bMarks[start_line] + state.tShift[start_line]
    found = BLOCK_LINE.match(state.src[begin : state.eMarks[start_line]])
    if not found:
        return False
    if not silent:
        token = state.push("math_block", "div", 0)
        kind, key, tex, number = found.groups()
        token.meta = {"kind": kind, "key": key, "tex": tex, "number": number}
        token.map = [start_line, start_line + 1]
    state.line = start_line + 1
    return True


def _number(number: str | None) -> str:
    return f'<span class="eqno">({number})</span>' if number else ""


def make_renderer(resolve: Resolver) -> Callable[[str], str]:
    """A Markdown-to-HTML function whose placeholders are resolved by resolve(kind, key, display)."""
    md = MarkdownIt("commonmark", {"html": False, "typographer": False})
    md.inline.ruler.before("escape", "math_inline", _inline_math)
    md.inline.ruler.before("math_inline", "placeholder_inline", _inline_placeholder)
    md.block.ruler.before("paragraph", "math_block", _block, {"alt": ["paragraph"]})

    # markdown-it calls each renderer with (self, tokens, idx, options, env).
    def render_inline_math(self, tokens, idx, options, env) -> str:  # noqa: ARG001
        return mathml(tokens[idx].content, display="inline")

    def render_inline_placeholder(self, tokens, idx, options, env) -> str:  # noqa: ARG001
        meta = tokens[idx].meta
        return resolve(meta["kind"], meta["key"], False)

    def render_block(self, tokens, idx, options, env) -> str:  # noqa: ARG001
        meta = tokens[idx].meta
        if meta["tex"] is not None:
            body = f'<div class="formula">{mathml(meta["tex"].strip())}</div>'
            return f'<div class="equation">{body}{_number(meta["number"])}</div>\n'
        body = resolve(meta["kind"], meta["key"], True)
        if not meta["number"]:
            return body + "\n"
        return f'<div class="equation numbered">{body}{_number(meta["number"])}</div>\n'

    md.add_render_rule("math_inline", render_inline_math)
    md.add_render_rule("placeholder_inline", render_inline_placeholder)
    md.add_render_rule("math_block", render_block)

    def render(source: str) -> str:
        out = md.render(source)
        leftover = re.search(r"\{\{[^}]*\}\}", out)
        if leftover:
            raise PlaceholderError(f"malformed placeholder left in the page: {leftover.group(0)}")
        return out

    return render
