"""Writes docs/api.md, the JSON API's reference: the prose conventions below, then every route and
type as the server's own OpenAPI schema describes them (`python -m docs.api_doc`).

Generated, so the document cannot drift from the routes: tests/api/test_api_doc.py fails when a route or
field changes and docs/api.md was not written anew.
"""

import sys
from pathlib import Path
from typing import Any

OUT = Path(__file__).with_name("api.md")

CONVENTIONS = """\
# The rplab JSON API

Autograders, notebooks and rplab's own pages call these routes. This page is written from the
server's OpenAPI schema (`GET /openapi.json`, browsable at `/docs`) by `python -m docs.api_doc`;
the prose here says what the schema cannot.

## Conventions

- **A promise**: paths and field names listed here are kept; fields and routes are added, never
  renamed or removed.
- **Units**: SI throughout (m, kg, kg m², s, N, N m), angles in radians; numbers are JSON numbers,
  never strings. `GET /api/robot` gives the default robot with every field's unit and meaning.
- **Expressions** (robot descriptions' entries, typed motions q(t), answers to check) are text in the
  checker's grammar (`GET /api/check/grammar`): `+ - * / ^`, the functions it lists, `pi`, and the
  names the context allows (joint variables `q1..qn`, `dq1..`, `ddq1..`, the robot's parameter names,
  `t` in motions). The server reads them with its own parser, in worker processes with CPU, memory and
  size limits; it never evaluates them as code.
- **Robots**: routes under `/api/robots/` take `robot` as a preset's name (`GET /api/robots/presets`)
  or a full description (Denavit–Hartenberg joints, links with mass, centre of mass and inertia,
  gravity, tool, parameter values; optionally each joint's viscous and Coulomb `friction`, a term
  tau_f = F_v dq + F_c sign(dq) of the model, its own step and its own columns of Y a; `payloads`,
  point masses on links folded into them; a `base`, frame 0 placed in the world frame, so positions,
  Jacobians and gravity are the world's; `"coordinates": "absolute"` for a planar revolute arm, q_i then
  link i's angle to the base, q1 + ... + qi in DH terms, in which the model is derived, shown and
  checked). Every entry but an angle is a polynomial in the parameter names with rational coefficients
  or a quotient of two (a load's centre of mass `(m2*dc2 + mp*l2)/(m2 + mp)`, a mass `m/(1 + k)`),
  whose denominator is not 0 at the values (else a 422 naming the entry); `values`
  overrides parameter values for one request.

## Errors

- **422**: a field out of range, missing, non-finite or of the wrong type, an expression outside the
  grammar, a description that is not a robot (an M(q) that is not positive definite included), or a
  question without an answer (a singular Jacobian): the body is FastAPI's `detail` list, each entry
  naming the field (`loc`) and the rule (`msg`).
- **413**: a body above the server's limit (`rplab serve --max-body-bytes`, default 1 MiB); **431**: request
  headers above 32 kB.
- **503** with `Retry-After`: the bounded pool that would do the work (answer checking, a new robot's
  derivation, long simulations) is full; `/api/health` and the labs keep answering meanwhile.
- Never a 500 and never a hang: every route answers within a bounded time whatever it is sent.

## Routes
"""


def _ref_name(ref: str) -> str:
    return ref.rsplit("/", 1)[-1]


def _anchor(name: str) -> str:
    return f"[`{name}`](#{name.lower()})"


def type_of(schema: dict[str, Any]) -> str:
    """A schema's type in a few words: `number ≥ 0`, `array of 2 number`, a link to a named type."""
    if "$ref" in schema:
        return _anchor(_ref_name(schema["$ref"]))
    if "const" in schema:
        return f"`{schema['const']!r}`".replace("'", '"')
    if "enum" in schema:
        return " \\| ".join(f'`"{v}"`' if isinstance(v, str) else f"`{v}`" for v in schema["enum"])
    for key in ("anyOf", "oneOf"):
        if key in schema:
            kinds = [type_of(s) for s in schema[key] if s.get("type") != "null"]
            optional = " or null" if any(s.get("type") == "null" for s in schema[key]) else ""
            return " or ".join(dict.fromkeys(kinds)) + optional
    if "allOf" in schema and len(schema["allOf"]) == 1:
        return type_of(schema["allOf"][0])
    numeric = any(k in schema for k in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"))
    kind = schema.get("type", "number" if numeric else "any")
    if kind == "array":
        size = ""
        if schema.get("minItems") is not None and schema.get("minItems") == schema.get("maxItems"):
            size = f"{schema['minItems']} × "
        elif schema.get("maxItems") is not None:
            size = f"≤ {schema['maxItems']} × "
        return f"array of {size}{type_of(schema.get('items', {}))}"
    if (
        kind == "object"
        and "additionalProperties" in schema
        and isinstance(schema["additionalProperties"], dict)
    ):
        return f"object of {type_of(schema['additionalProperties'])}"
    bounds = []
    for key, sign in (
        ("minimum", "≥"),
        ("exclusiveMinimum", ">"),
        ("maximum", "≤"),
        ("exclusiveMaximum", "<"),
    ):
        if key in schema:
            bounds.append(f"{sign} {schema[key]:g}")
    if "maxLength" in schema:
        bounds.append(f"≤ {schema['maxLength']} characters")
    return f"{kind}" + (f" ({', '.join(bounds)})" if bounds else "")


def _one_line(text: str | None) -> str:
    return " ".join((text or "").split()).replace("|", "\\|")


def _body_and_answer(op: dict[str, Any]) -> tuple[str, str]:
    body = op.get("requestBody", {}).get("content", {}).get("application/json", {}).get("schema")
    ok = op.get("responses", {}).get("200", {}).get("content", {})
    answer = ok.get("application/json", {}).get("schema")
    kind = next(iter(ok), "")
    body_text = type_of(body) if body else "—"
    answer_text = (
        type_of(answer) if answer else (f"`{kind}`" if kind and kind != "application/json" else "JSON")
    )
    return body_text, answer_text


def _parameters(op: dict[str, Any]) -> list[str]:
    return [
        f"`{p['name']}` ({p['in']}, {type_of(p.get('schema', {}))}): {_one_line(p.get('description'))}".rstrip(
            ": "
        )
        for p in op.get("parameters", [])
    ]


def routes(spec: dict[str, Any]) -> list[str]:
    """One section per route, in the order the server declares them."""
    lines = []
    for path, methods in spec["paths"].items():
        for method, op in methods.items():
            body, answer = _body_and_answer(op)
            lines += [
                f"### `{method.upper()} {path}`",
                "",
                f"**{_one_line(op.get('summary'))}.** {_one_line(op.get('description'))}",
                "",
            ]
            for parameter in _parameters(op):
                lines.append(f"- parameter {parameter}")
            statuses = ", ".join(sorted(op.get("responses", {})))
            lines += [f"- body: {body}", f"- answer: {answer}", f"- statuses in the schema: {statuses}", ""]
    return lines


def _properties(schema: dict[str, Any]) -> dict[str, Any]:
    """The fields of a type; a type written as alternatives over one set of fields lists that set."""
    if "properties" in schema and any(
        "type" in p or "$ref" in p or "anyOf" in p for p in schema["properties"].values()
    ):
        return schema["properties"]
    for key in ("allOf", "anyOf", "oneOf"):
        for part in schema.get(key, []):
            found = _properties(part)
            if found:
                return found
    return {}


def types(spec: dict[str, Any]) -> list[str]:
    """One table per named type: field, type, required, meaning."""
    lines = ["## Types", ""]
    for name, schema in sorted(spec["components"]["schemas"].items(), key=lambda item: item[0].lower()):
        lines += [f"### {name}", ""]
        if schema.get("description"):
            lines += [_one_line(schema["description"]), ""]
        fields = _properties(schema)
        if not fields:
            lines += [f"{type_of(schema)}", ""]
            continue
        required = set(schema.get("required", []))
        lines += ["| field | type | required | meaning |", "|---|---|---|---|"]
        for field, sub in fields.items():
            meaning = _one_line(sub.get("description") or sub.get("title"))
            lines.append(f"| `{field}` | {type_of(sub)} | {'yes' if field in required else ''} | {meaning} |")
        lines.append("")
    return lines


def api_document(spec: dict[str, Any]) -> str:
    """The whole of docs/api.md for one OpenAPI schema."""
    return CONVENTIONS + "\n" + "\n".join(routes(spec) + types(spec)).rstrip() + "\n"


def main() -> None:
    from app.main import create_app

    OUT.write_text(api_document(create_app().openapi()), encoding="utf-8")
    print(f"wrote {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
