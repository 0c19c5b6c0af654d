"""The STACK question of a family that draws its numbers with rand(): run in Maxima with STACK's library
and its seeding (stack_randseed, as STACK does per deployed seed), for several seeds: the same seed draws
the same numbers, the numbers lie in the ranges rplab's own variants draw from, the robot stays
physical (M positive definite), and each teacher's answer equals rplab's derived one on those numbers."""

import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import sympy as sp

from app.variants import families as fam
from app.variants import variant
from app.variants.moodle import quiz
from app.variants.variant import draw, inertia_function
from tests.typed_answers import SEEDS
from tests.variants.test_export_stack_answers import STACK, stack_maxima

STACK_SEEDS = (1, 2, 3, 17, 123, 9999)


def drawn_questions(template: str) -> list[tuple[ET.Element, str]]:
    root = ET.fromstring(quiz([template], SEEDS[template], ["stack"]))
    out = []
    for q in root.findall("question[@type='stack']"):
        if q.findtext("idnumber").endswith("-drawn"):
            out.append((q, re.match(r"rplab \w+ (\S+),", q.findtext("questionnote/text"))[1]))
    return out


def rplab_ranges(template: str, family: str) -> dict[str, tuple[float, float]]:
    """The least and greatest value of each number over 400 of rplab's own variants of the family."""
    seen: dict[str, list[float]] = {}
    for seed in range(400):
        preset, numbers = draw(template, seed)
        if preset == family:
            for sym, value in numbers.items():
                seen.setdefault(sym.name, []).append(float(value))
    return {name: (min(v), max(v)) for name, v in seen.items()}


@pytest.mark.parametrize("template", list(SEEDS))
def test_stack_draws_numbers_in_rplabs_ranges_and_grades_with_rplabs_answers(template):
    stack_maxima()
    rng = np.random.default_rng(5)
    for q, family in drawn_questions(template):
        v = variant(template, next(s for s in SEEDS[template] if draw(template, s)[0] == family))
        assert [int(s.text) for s in q.findall("deployedseed")] == [
            s for s in SEEDS[template] if draw(template, s)[0] == family
        ]
        variables = q.findtext("questionvariables/text").replace(";\n", "$\n").rstrip(";") + "$"
        names = list(v.values)
        point = {s: float(rng.uniform(0.3, 1.2)) for a in v.questions for s in a.variables}
        script = [
            f'file_search_maxima: append(["{STACK}/###.{{mac,mc}}"], file_search_maxima)$',
            f'file_search_lisp: append(["{STACK}/###.{{lisp}}"], file_search_lisp)$',
            'load("stackmaxima.mac")$',
            "display2d: false$",
            "fpprintprec: 17$",
        ]
        for run, seed in enumerate((*STACK_SEEDS, STACK_SEEDS[0])):  # the first seed twice: same draw
            script += [f"stack_randseed({seed})$", variables]
            script += [f'print("V", {run}, "{n}", float({n}))$' for n in names]
            at = ", ".join(f"{s.name} = {x!r}" for s, x in point.items())
            for i in range(1, len(v.questions) + 1):
                script.append(f'print("T", {run}, {i}, float(subst([{at}], ta{i})))$')
            assigned = re.findall(r"^(\w+):", variables, re.M)
            script.append(f"kill({', '.join(assigned)})$")
        out = subprocess.run(
            [stack_maxima(), "--very-quiet", "-"], input="\n".join(script) + "\n",
            capture_output=True, text=True, timeout=300,
        ).stdout  # fmt: skip
        drawn: dict[int, dict[str, float]] = {}
        for m in re.finditer(r"^V (\d+) (\w+) (\S+)\s*$", out, re.M):
            drawn.setdefault(int(m[1]), {})[m[2]] = float(m[3])
        teacher = {
            (int(m[1]), int(m[2])): float(m[3]) for m in re.finditer(r"^T (\d+) (\d+) (\S+)\s*$", out, re.M)
        }
        runs = len(STACK_SEEDS) + 1
        assert len(drawn) == runs and all(len(d) == len(names) for d in drawn.values()), out[-2000:]
        assert drawn[0] == drawn[runs - 1]  # deterministic per seed
        assert len({tuple(d.values()) for d in drawn.values()}) == len(STACK_SEEDS)  # seeds differ
        ranges = rplab_ranges(template, family)
        m = fam.model(family)
        for run, numbers in drawn.items():
            for name, value in numbers.items():
                low, high = ranges[name]
                assert low - 1e-9 <= value <= high + 1e-9 or (name.startswith("I") and value >= 1e-3), (
                    name,
                    value,
                )
            params = [numbers[p.name] for p in m.parameters]
            for qs in np.random.default_rng(run).uniform(-np.pi, np.pi, (6, m.n)):
                assert np.all(np.linalg.eigvalsh(np.array(inertia_function(family)(qs, params), float)) > 0)
            subs = {sp.Symbol(n): x for n, x in numbers.items()}
            for i, a in enumerate(fam.answers(template, family), start=1):
                by_name = {s.name: x for s, x in subs.items()} | {s.name: x for s, x in point.items()}
                expected = float(a.expr.xreplace({s: by_name[s.name] for s in a.expr.free_symbols}))
                assert teacher[(run, i)] == pytest.approx(expected, rel=1e-9, abs=1e-12), (
                    family,
                    run,
                    a.name,
                )
