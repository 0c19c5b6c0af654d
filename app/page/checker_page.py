"""'What the checker accepts' as a page: the parser's own grammar (app.check.grammar) set out for reading.

Every example on it was read by the parser itself when the grammar was built; the same data stays
machine-readable at GET /api/check/grammar.
"""

import html
from functools import cache

from app import check
from app.site import head_links, site_bar

LIMIT_WORDS = {
    "length": "characters in one answer",
    "depth": "levels of nested parentheses and operators",
    "nodes": "operators, names and numbers in one answer",
    "digits": "digits in one number",
    "numeric_exponent": "largest exponent of a power of numbers",
    "combined_exponent": "largest exponent once powers of powers are multiplied out",
    "number_bits": "bits of an exact number",
    "root_number_bits": "bits of a number under a root",
}


def _e(value: object) -> str:
    return html.escape(str(value))


def _code_list(items) -> str:
    return ", ".join(f"<code>{_e(i)}</code>" for i in items)


def _table(caption: str, head: tuple[str, ...], rows) -> str:
    ths = "".join(f'<th scope="col">{_e(h)}</th>' for h in head)
    body = "".join("<tr>" + "".join(f"<td>{cell}</td>" for cell in row) + "</tr>" for row in rows)
    return (
        f'<div class="table-box" tabindex="0" role="group" aria-label="{_e(caption)}"><table>'
        f"<caption>{_e(caption)}</caption><thead><tr>{ths}</tr></thead><tbody>{body}</tbody></table></div>"
    )


def _section(ident: str, title: str, body: str) -> str:
    return f'<section aria-labelledby="{ident}"><h2 id="{ident}">{_e(title)}</h2>{body}</section>'


@cache
def checker_page() -> str:
    """The page at /checker/: names, functions, numbers, products, Unicode, refusals and limits."""
    g = check.grammar()
    names = g["names"]
    examples = g["examples"]
    implicit = g["implicit_multiplication"]
    derivatives = [n for n in names["symbols"] if n.startswith(("dq", "ddq"))]
    sections = [
        _section(
            "c-names",
            "Names",
            f"<p>The exam's symbols: {_code_list(names['symbols'])}. Time derivatives are spelled out: "
            "q̇1 is <code>dq1</code>, q̈1 is <code>ddq1</code> "
            f"(here: {_code_list(derivatives)}).</p>"
            f"<p>Short forms: {', '.join(f'<code>{_e(k)}</code> = <code>{_e(v)}</code>' for k, v in names['shorthand'].items())}. "
            f"Constants: {', '.join(f'<code>{_e(k)}</code> ({_e(v)})' for k, v in names['constants'].items())}.</p>"
            f"<p>{_e(names['rule'][:1].upper() + names['rule'][1:])}.</p>",
        ),
        _section(
            "c-functions",
            "Functions",
            _table(
                "Functions the checker knows",
                ("type", "meaning"),
                ((f"<code>{_e(k)}(…)</code>", _e(v)) for k, v in g["functions"].items()),
            ),
        ),
        _section("c-numbers", "Numbers", f"<p>{_e(g['numbers'])}.</p>"),
        _section(
            "c-products",
            "Operators and products",
            f"<p>Operators: {_code_list(g['operators'])}.</p>"
            f"<ul>{''.join(f'<li>{_e(p)}</li>' for p in g['precedence'])}</ul>"
            f"<p>A product without <code>*</code> is accepted after {_e(implicit['accepted'])}.</p>"
            f"<p>Refused, because it reads two ways:</p><ul>{''.join(f'<li>{_e(r)}</li>' for r in implicit['refused'])}</ul>",
        ),
        _section(
            "c-unicode",
            "Unicode",
            _table(
                "Characters read as ASCII",
                ("typed", "read as"),
                (
                    (f"<code>{_e(k)}</code>", f"<code>{_e(v)}</code>")
                    for k, v in g["unicode"]["read_as"].items()
                ),
            )
            + _table(
                "Characters refused, and what to type instead",
                ("typed", "type instead"),
                ((f"<code>{_e(k)}</code>", _e(v)) for k, v in g["unicode"]["refused"].items()),
            ),
        ),
        _section(
            "c-refused",
            "Names refused",
            _table(
                "Names refused, and why",
                ("typed", "why, and what to type"),
                ((f"<code>{_e(k)}</code>", _e(v)) for k, v in g["refused_names"].items()),
            ),
        ),
        _section(
            "c-examples",
            "Examples, as the checker reads them",
            _table(
                "Accepted answers",
                ("typed", "read as"),
                (
                    (f"<code>{_e(x['answer'])}</code>", f"<code>{_e(x['read_as'])}</code>")
                    for x in examples["accepted"]
                ),
            )
            + _table(
                "Refused answers",
                ("typed", "column", "the checker says"),
                (
                    (f"<code>{_e(x['answer'])}</code>", _e(x["column"]), _e(x["message"]))
                    for x in examples["refused"]
                ),
            ),
        ),
        _section(
            "c-limits",
            "Limits",
            _table(
                "What one answer may hold at most",
                ("limit", "at most"),
                ((_e(LIMIT_WORDS.get(k, k)), _e(v)) for k, v in g["limits"].items()),
            ),
        ),
        _section(
            "c-grammar",
            "The grammar",
            '<pre class="grammar" tabindex="0" aria-label="The grammar">'
            + _e("\n".join(g["grammar"]))
            + "</pre>",
        ),
    ]
    return (
        '<!doctype html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        "<title>What the checker accepts · rplab</title>"
        f'{head_links()}<link rel="stylesheet" href="/static/page.css">'
        '<link rel="stylesheet" href="/static/robots.css"></head><body>'
        '<a class="skip" href="#main">Skip to the syntax</a>'
        + site_bar()
        + '<header class="site"><div class="site-inner"><h1>What the checker accepts <span>how to type '
        "an answer on the exam page, a robot's page or a variant</span></h1></div></header>"
        '<main id="main"><p>Answers are plain text, for example <code>m2*q2^2 + I1</code>. '
        'The same rules as data: <a href="/api/check/grammar">GET /api/check/grammar</a> (JSON).</p>'
        + "".join(sections)
        + '</main><footer><p><a href="/">The exam</a> · <a href="/docs">JSON API</a></p></footer></body></html>'
    )
