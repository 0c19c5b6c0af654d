"""docs/api.md is the server's own schema written out: it fails here when a route changes unwritten."""

from app.main import create_app
from docs.api_doc import OUT, api_document


def test_the_api_document_is_written_from_the_current_schema():
    spec = create_app().openapi()
    assert OUT.read_text(encoding="utf-8") == api_document(spec), (
        "run `python -m docs.api_doc` and commit docs/api.md"
    )


def test_every_route_and_every_type_has_its_section():
    spec = create_app().openapi()
    text = OUT.read_text(encoding="utf-8")
    for path, methods in spec["paths"].items():
        for method in methods:
            assert f"### `{method.upper()} {path}`" in text
    for name in spec["components"]["schemas"]:
        assert f"### {name}\n" in text
