"""Exam variants: GET a variant, POST its answers for grading, GET the exports.

The template is in the path: /api/variants/{template}/{seed}[/grade], so one URL names one variant.
"""

from typing import Annotated, Any, Literal

from fastapi import APIRouter, HTTPException, Path, Query, Request
from fastapi.responses import Response, StreamingResponse
from pydantic import BaseModel, Field

from app.api.lecturer import require_answers
from app.check import MAX_LENGTH, CheckerBusy, UnknownQuantity
from app.steps import text
from app.variants import TEMPLATES, variant
from app.variants.grading import grade, gradescope
from app.variants.moodle import stream
from app.variants.prairielearn import folders
from app.variants.variant import MAX_SEED, parse_seeds

router = APIRouter(tags=["variants"])

TemplateId = Literal[tuple(TEMPLATES)]  # an enum in the schema: clients and fuzzers see the five names
TemplateName = Annotated[TemplateId, Path(description="the exercise type", examples=["ex1"])]
Seed = Annotated[int, Path(ge=0, le=MAX_SEED, description=f"an integer in 0..{MAX_SEED}", examples=[1])]
MAX_ANSWERS = 40


def _unprocessable(loc: list, rule: str, msg: str, **ctx: Any) -> HTTPException:
    return HTTPException(
        status_code=422,
        detail=[{"loc": loc, "msg": msg, "type": f"variants.{rule}", "ctx": {"rule": rule, **ctx}}],
    )


def _template(name: str) -> str:
    if name not in TEMPLATES:
        raise _unprocessable(
            ["path", "template"],
            "unknown_template",
            f"unknown template; templates: {', '.join(TEMPLATES)}",
            allowed=list(TEMPLATES),
        )
    return name


class GradeRequest(BaseModel):
    """A student's answers to one variant, by quantity name, in the checker's syntax."""

    answers: dict[Annotated[str, Field(max_length=40)], Annotated[str, Field(max_length=4 * MAX_LENGTH)]] = (
        Field(max_length=MAX_ANSWERS, description="quantity name -> answer text")
    )
    format: Literal["rplab", "gradescope"] = Field(
        default="rplab", description="'gradescope': Gradescope's results.json shape (score, tests[])"
    )

    feedback: Literal["grading", "practice"] = Field(
        default="grading",
        description="'practice': a wrong constant factor's value is told (your answer is 3/2 times the "
        "right one); 'grading' (default): only the kind of mistake, which gives no answer away",
    )

    # The example suits every template and seed (a quantity's name depends on both, e.g. M22 exists for
    # ex1 only): no answer given, every question scores 0. GET the variant for its names.
    model_config = {"json_schema_extra": {"examples": [{"answers": {}, "format": "rplab"}]}}


@router.get("/api/variants/templates")
def templates() -> list[dict]:
    """The templates: name, title, robot families."""
    return [{"name": t.name, "title": t.title, "families": list(t.families)} for t in TEMPLATES.values()]


def variant_json(template: str, seed: int, solution: bool) -> dict:
    """A variant as JSON: statement, robot, numbers, questions (with their answers if asked)."""
    v = variant(template, seed)
    return {
        "template": v.template,
        "seed": v.seed,
        "title": TEMPLATES[template].title,
        "robot": v.robot,
        "statement": v.statement,
        "note": v.note,
        "values": {k: text(val) for k, val in v.values.items()},
        "questions": [
            {
                "name": q.name,
                "symbol": q.symbol,
                "meaning": q.meaning,
                "unit": q.unit,
                "variables": [s.name for s in q.variables],
                **({"answer": text(q.expr), "value": q.value} if solution else {}),
            }
            for q in v.questions
        ],
    }


LECTURER_ONLY = {401: {"description": "exam mode: the lecturer's secret is needed (Authorization: Bearer)"}}


@router.get("/api/variants/{template}/{seed}", responses=LECTURER_ONLY)
def get_variant(request: Request, template: TemplateName, seed: Seed, solution: bool = Query(False)) -> dict:
    """The variant (template, seed); with solution=true, the derived answers too (in exam mode, for the
    lecturer only)."""
    if solution:
        require_answers(request)
    return variant_json(_template(template), seed, solution)


@router.post(
    "/api/variants/{template}/{seed}/grade",
    responses={
        422: {"description": "unknown template or quantity, bad seed"},
        503: {"description": "checker busy"},
    },
)
def grade_variant(template: TemplateName, seed: Seed, body: GradeRequest) -> dict:
    """Grade a submission: per question verdict, score (0/1), the checker's feedback; the total."""
    v = variant(_template(template), seed)
    try:
        graded = grade(v, body.answers, practice=body.feedback == "practice")
    except UnknownQuantity as exc:
        raise _unprocessable(
            ["body", "answers", exc.quantity], "unknown_quantity", str(exc), allowed=exc.names
        ) from None
    except CheckerBusy as exc:
        raise HTTPException(status_code=503, detail=str(exc), headers={"Retry-After": "1"}) from None
    return gradescope(graded) if body.format == "gradescope" else graded


# Seeds of at most 9 digits (below MAX_SEED, so every one the pattern allows exists); 'N-M' counts down
# when M < N. How many seeds a range holds no pattern can count: that rule (MAX_API_SEEDS) is stated
# in the parameter's description.
SEEDS_PATTERN = r"^[0-9]{1,9}(-[0-9]{1,9})?(,[0-9]{1,9}(-[0-9]{1,9})?)*$"
MAX_API_SEEDS = 200  # an export over HTTP stays a few seconds of work; the CLI takes up to 2000


def _seeds(spec: str) -> list[int]:
    try:
        seeds = parse_seeds(spec)
    except ValueError as exc:
        raise _unprocessable(["query", "seeds"], "seeds", str(exc)) from None
    if len(seeds) > MAX_API_SEEDS:
        raise _unprocessable(["query", "seeds"], "too_many", f"at most {MAX_API_SEEDS} seeds over the API")
    return seeds


# the seeds of an export: a few ranges and numbers, bounded in length and in count
Seeds = Annotated[
    str,
    Query(
        max_length=200,
        pattern=SEEDS_PATTERN,
        description=f"e.g. 1-200 or 1,5,9-12 (at most {MAX_API_SEEDS} seeds in all)",
    ),
]


@router.get(
    "/api/export/moodle",
    response_class=Response,
    responses={200: {"content": {"application/xml": {}}}, **LECTURER_ONLY},
)
def export_moodle(
    request: Request,
    template: Annotated[TemplateId, Query(description="the exercise type")],
    seeds: Seeds = "1-20",
    qtype: Annotated[
        list[Literal["stack", "formulas"]],
        Query(
            description="STACK questions; Formulas questions (qtype_formulas) for the variants' numbers "
            "(T*, the holding torques); repeatable, default both"
        ),
    ] = ["stack", "formulas"],  # noqa: B006 (FastAPI copies query defaults)
) -> Response:
    """Moodle XML: one STACK question per seed, one Formulas question per seed that asks numbers
    (the same bytes as `rplab export moodle`), streamed one question at a time."""
    require_answers(request)
    seed_list = _seeds(seeds)
    return StreamingResponse(
        stream([_template_query(template)], seed_list, qtype), media_type="application/xml"
    )


@router.get(
    "/api/export/prairielearn",
    response_class=Response,
    responses={200: {"content": {"application/zip": {}}}, **LECTURER_ONLY},
)
def export_prairielearn(
    request: Request,
    template: Annotated[TemplateId, Query(description="the exercise type")],
    seeds: Seeds = "1-20",
) -> Response:
    """PrairieLearn question folders as a zip (fixed timestamps: same input, same bytes)."""
    import io
    import zipfile

    require_answers(request)
    seed_list = _seeds(seeds)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for folder, files in folders(_template_query(template), seed_list).items():
            for name, content in sorted(files.items()):
                z.writestr(zipfile.ZipInfo(f"{folder}/{name}", date_time=(2024, 9, 19, 0, 0, 0)), content)
    return Response(buffer.getvalue(), media_type="application/zip")


def _template_query(name: str) -> str:
    if name not in TEMPLATES:
        raise _unprocessable(
            ["query", "template"], "unknown_template", f"unknown template; templates: {', '.join(TEMPLATES)}"
        )
    return name
