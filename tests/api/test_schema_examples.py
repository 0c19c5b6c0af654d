"""Every example in /openapi.json is accepted: each request body example, with every combination of
the values its path and query parameters name (their examples and every value of their enum, else
their default), answers 2xx. An example is what a reader copies first."""

import itertools
import re

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.settings import Settings

app = create_app(Settings(lab=False))
SPEC = app.openapi()


def _resolve(schema: dict) -> dict:
    ref = schema.get("$ref")
    return SPEC["components"]["schemas"][ref.rsplit("/", 1)[1]] if ref else schema


def parameter_values(parameter: dict) -> list:
    """The values the schema names for a parameter: its examples and every value of its enum (a body's
    example must suit each of them: a fuzzer, or a reader, combines them freely), else its default."""
    schema = _resolve(parameter.get("schema", {}))
    named = [parameter["example"]] if "example" in parameter else []
    for source in (parameter.get("examples"), schema.get("examples")):
        if source:
            named += list(source.values()) if isinstance(source, dict) else list(source)
    named += [v for v in schema.get("enum", []) if v not in named]
    if not named and "default" in schema:
        named = [schema["default"]]
    return named


def body_examples(operation: dict) -> list:
    content = operation.get("requestBody", {}).get("content", {}).get("application/json")
    if content is None:
        return [None]
    schema = _resolve(content.get("schema", {}))
    return list(content.get("examples", {}).values()) or schema.get("examples") or []


def cases() -> list:
    out = []
    for path, operations in SPEC["paths"].items():
        for method, operation in operations.items():
            parameters = operation.get("parameters", [])
            choices = [parameter_values(p) for p in parameters]
            if any(not c and p.get("required") for c, p in zip(choices, parameters, strict=True)):
                continue  # a required parameter without an example, enum or default: nothing to copy
            for body in body_examples(operation):
                for values in itertools.product(*[c or [None] for c in choices]):
                    out.append(
                        (method, path, [(p, v) for p, v in zip(parameters, values, strict=True)], body)
                    )
    return out


CASES = cases()


def test_every_route_with_a_request_body_has_an_example():
    with_body = [(m, p) for p, ops in SPEC["paths"].items() for m, o in ops.items() if "requestBody" in o]
    assert {(m, p) for m, p, _, body in CASES if body is not None} == set(with_body)


@pytest.mark.parametrize(
    ("method", "path", "parameters", "body"),
    CASES,
    ids=[f"{m} {p} {' '.join(str(v) for _, v in ps)}".strip() for m, p, ps, _ in CASES],
)
def test_every_example_is_accepted(method, path, parameters, body):
    url, query = path, {}
    for parameter, value in parameters:
        if value is None:
            continue
        if parameter["in"] == "path":
            url = url.replace("{" + parameter["name"] + "}", str(value))
        elif parameter["in"] == "query":
            query[parameter["name"]] = value
    with TestClient(app) as client:
        r = client.request(method.upper(), url, params=query, json=body)
    assert 200 <= r.status_code < 300, (method, url, query, body, r.status_code, r.text[:400])


@pytest.mark.parametrize("seeds", ["999999999", "5-3", "0,999999999-999999990", "199-0"])
def test_every_seed_list_the_pattern_allows_is_exported_within_the_stated_count(seeds):
    with TestClient(app) as client:
        r = client.get("/api/export/moodle", params={"template": "ex2", "seeds": seeds, "qtype": "stack"})
        assert r.status_code == 200, r.text
        names = re.findall(r"seed (\d+)</text>", r.text)
        if seeds == "5-3":
            assert names == ["5", "4", "3"]  # a range written downwards counts down
        too_many = client.get("/api/export/moodle", params={"template": "ex2", "seeds": "0-200"})
        assert too_many.status_code == 422 and "at most 200" in too_many.text  # the description's rule
