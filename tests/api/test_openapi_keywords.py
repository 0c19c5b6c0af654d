"""Every bound in the OpenAPI schema is a JSON Schema keyword: pydantic writes a bound it cannot place
(one standing after a validator) as "ge"/"le", which validators and fuzzers ignore, so the published
schema would allow what the server refuses."""

PYDANTIC_ONLY = {"ge", "le", "gt", "lt", "multiple_of", "min_length", "max_length"}


def stray_keywords(node, path: str = "") -> list[str]:
    """The paths of schema objects holding pydantic's constraint names instead of JSON Schema's."""
    found = []
    if isinstance(node, dict):
        if node.get("type") in ("integer", "number", "string", "array") and PYDANTIC_ONLY & set(node):
            found.append(f"{path}: {sorted(PYDANTIC_ONLY & set(node))}")
        for key, value in node.items():
            found += stray_keywords(value, f"{path}/{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            found += stray_keywords(value, f"{path}[{i}]")
    return found


def test_every_bound_of_the_schema_is_a_json_schema_keyword(client):
    assert stray_keywords(client.get("/openapi.json").json()) == []


def test_the_check_sees_a_stray_bound():
    assert stray_keywords({"a": {"type": "integer", "ge": 1}}) == ["/a: ['ge']"]
