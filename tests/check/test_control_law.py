"""Typed control laws judged against the course's laws: right forms, the usual mistakes, rewritings,
the reading of products as matrix products, and the table against the engine's laws."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app import robots
from app.check import control_law
from app.check.control_law import LAWS, judge_law, torque
from app.check.matrices import ShapeError, evaluate
from app.grammar.parser import AnswerSyntaxError, plain
from app.robots.control.adaptive import adaptive, regressor
from app.robots.control.laws import Reference, computed_torque, gain_matrix, pd_constant_gravity, pd_gravity
from app.robots.control.plant import plant
from app.robots.control.tracking import (
    TaskReference,
    cartesian_task,
    computed_torque_cartesian,
    passivity,
    pd_feedforward,
)
from app.robots.redundancy.kinematics import chain
from app.robots.redundancy.tasks import evaluate as evaluate_task

# Each law as a student may write it, expanded with the names' definitions (not the table's text).
WRITTEN = {
    "computed-torque": "M*ddq_d + M*Kd*(dq_d - dq) + M*Kp*(q_d - q) + C*dq + g",
    "computed-torque-cartesian": "M*J^-1*(ddx_d + Kd*(dx_d - J*dq) + Kp*(x_d - x)) - M*J^-1*dJ*dq + C*dq + g",
    "pd-gravity": "-Kd*dq + Kp*(q_d - q) + g",
    "pd-constant-gravity": "g_d + Kp*q_d - Kp*q - Kd*dq",
    "pd-feedforward": "Kd*(dq_d - dq) + Kp*(q_d - q) + M_d*ddq_d + c_d + g_d",
    "passivity": "M*(ddq_d + Lambda*(dq_d - dq)) + C*(dq_d + Lambda*e) + g + Kd*(de + Lambda*e)",
    "adaptive": "Kd*(dq_d + Lambda*(q_d - q) - dq) + Y*a_hat",
}

# The usual mistakes, typed as a student makes them: (law, answer, the mistake named, what its sentence says).
MISTAKES = [
    ("computed-torque", "M*(Kd*de + Kp*e) + c + g", "missing_feedforward", "feedforward is missing"),
    ("computed-torque", "M*(ddq_d + Kd*de - Kp*e) + c + g", "sign", "position error"),
    ("computed-torque", "M*(ddq_d - Kd*de + Kp*e) + c + g", "sign", "velocity error"),
    ("computed-torque", "M*(ddq_d + Kd*de + Kp*e) + g", "missing_term", "Coriolis"),
    ("computed-torque", "M*(ddq_d + Kd*de + Kp*e) + c", "missing_term", "gravity term g"),
    ("computed-torque", "(ddq_d + Kd*de + Kp*e)*M + c + g", "matrix_side", "M is on the wrong side"),
    ("computed-torque", "M*(ddq_d - Kd*dq + Kp*e) + c + g", "damping_on_dq", "Kd multiplies dq"),
    ("computed-torque", "M*ddq_d + Kd*de + Kp*e + c + g", "gains_outside_M", "inside M*(...)"),
    (
        "computed-torque-cartesian",
        "M*J^-1*(ddx_d + Kd*de_x + Kp*e_x) + c + g",
        "missing_term",
        "-dJ*dq is missing",
    ),
    (
        "computed-torque-cartesian",
        "J^-1*M*(ddx_d + Kd*de_x + Kp*e_x - dJ*dq) + c + g",
        "matrix_order",
        "wrong order",
    ),
    (
        "computed-torque-cartesian",
        "M*(ddx_d + Kd*de_x + Kp*e_x - dJ*dq) + c + g",
        "missing_inverse",
        "J^-1 is missing",
    ),
    (
        "computed-torque-cartesian",
        "M*J^-1*(Kd*de_x + Kp*e_x - dJ*dq) + c + g",
        "missing_feedforward",
        "ddx_d",
    ),
    ("pd-gravity", "Kp*e + Kd*dq + g", "sign", "damping"),
    ("pd-gravity", "Kp*(q - q_d) - Kd*dq + g", "sign", "position error"),
    ("pd-gravity", "Kp*e - Kd*dq", "missing_term", "gravity compensation g is missing"),
    ("pd-gravity", "Kp*e - Kd*dq + g_d", "other_law", "constant compensation of another law"),
    ("pd-constant-gravity", "Kp*e - Kd*dq + g", "other_law", "g(q) at the current q"),
    ("pd-constant-gravity", "Kp*e - Kd*dq", "missing_term", "g_d = g(q_d) is missing"),
    ("pd-feedforward", "c_d + g_d + Kp*e + Kd*de", "missing_feedforward", "feedforward is missing"),
    ("pd-feedforward", "M_d*ddq_d + c_d + g_d + Kp*e - Kd*dq", "damping_on_dq", "Kd multiplies dq"),
    ("pd-feedforward", "ddq_d*M_d + c_d + g_d + Kp*e + Kd*de", "matrix_side", "M_d is on the wrong side"),
    ("passivity", "C*dq_r + g + Kd*s", "missing_feedforward", "M*ddq_r is missing"),
    ("passivity", "M*ddq_r + c + g + Kd*s", "c_for_C_dq_r", "C*dq_r"),
    ("passivity", "M*ddq_r + C*dq_r + Kd*s", "missing_term", "gravity term g"),
    ("passivity", "M*ddq_r + dq_r*C + g + Kd*s", "matrix_side", "C is on the wrong side"),
    ("adaptive", "Y*a_hat - Kd*s", "sign", "Kd*s"),
    ("adaptive", "a_hat*Y + Kd*s", "matrix_side", "Y is on the wrong side"),
]


@pytest.mark.parametrize("law", list(LAWS))
def test_each_law_written_out_with_the_definitions_is_right(law):
    verdict = judge_law(law, WRITTEN[law])
    assert verdict["correct"], verdict
    assert verdict["checks"]["numeric"]["sizes"] == [2, 3, 4]


@pytest.mark.parametrize("law", list(LAWS))
def test_another_law_is_not_taken_for_this_one(law):
    for other in LAWS:
        if other != law:
            assert not judge_law(law, WRITTEN[other])["correct"], other


@pytest.mark.parametrize(("law", "answer", "kind", "said"), MISTAKES)
def test_each_usual_mistake_gets_its_sentence(law, answer, kind, said):
    verdict = judge_law(law, answer)
    assert not verdict["correct"]
    assert verdict["mistakes"] == [kind], verdict
    assert said in verdict["feedback_ascii"]


def test_the_feedback_shows_the_names_as_the_page_does():
    verdict = judge_law("passivity", "M*ddq_r + c + g + Kd*s")
    assert "C*q̇_r" in verdict["feedback"] and "Λ*e" in verdict["feedback"]
    assert "C*dq_r" in verdict["feedback_ascii"] and "Lambda*e" in verdict["feedback_ascii"]


def test_two_mistakes_at_once_are_both_named():
    verdict = judge_law("computed-torque", "M*(Kd*de + Kp*e) + g")
    assert sorted(verdict["mistakes"]) == ["missing_feedforward", "missing_term"]
    assert "feedforward" in verdict["feedback_ascii"] and "Coriolis" in verdict["feedback_ascii"]


def test_a_matrix_on_the_wrong_side_and_another_mistake_are_both_named():
    verdict = judge_law("computed-torque", "(Kd*de + Kp*e)*M + c + g")
    assert verdict["mistakes"] == ["matrix_side", "missing_feedforward"], verdict
    assert (
        "M is on the wrong side" in verdict["feedback_ascii"] and "feedforward" in verdict["feedback_ascii"]
    )


@pytest.mark.parametrize("law", list(LAWS))
def test_every_mistake_of_the_table_is_reachable(law):
    """No mistake is shadowed by another that gives the same torque (each sentence can be said)."""
    reference = control_law.read(LAWS[law].torque)
    for mistake in LAWS[law].mistakes:
        variant = control_law._variant(reference, (mistake,))
        verdict = judge_law(law, plain(variant))
        assert verdict["mistakes"] == [mistake.kind] and mistake.sentence == verdict["feedback_ascii"], (
            mistake
        )


def test_products_are_matrix_products_in_the_order_typed():
    assert not judge_law("computed-torque", "M*(ddq_d + Kd*de) + Kp*M*e + c + g")["correct"]
    assert judge_law("computed-torque", "M*(ddq_d + Kd*de) + M*Kp*e + c + g")["correct"]
    with pytest.raises(ShapeError, match="wrong side|left"):
        evaluate(control_law.read("e*M"), control_law.instances(False, 2)[0])


def test_a_small_extra_term_is_not_lost_in_the_tolerance():
    """Float error on these instances is ~1e-15 relative: a term 1e-8 the size of e is a difference."""
    verdict = judge_law("computed-torque", "M*(ddq_d + Kd*de + Kp*e) + c + g + 1e-8*e")
    assert not verdict["correct"]


@pytest.mark.parametrize(
    ("law", "answer", "kind", "said"),
    [
        (
            "computed-torque",
            "M*(ddq_d + Kd*de + 2*Kp*e) + c + g",
            "term_coefficient",
            "M*Kp*e is multiplied by 2",
        ),
        (
            "computed-torque",
            "M*(ddq_d + Kd*de/3) + M*Kp*e + c + g",
            "term_coefficient",
            "M*Kd*de is multiplied by 1/3",
        ),
        ("passivity", "M*ddq_r + C*dq_r - g + Kd*s", "sign", "g has the wrong sign"),
        ("adaptive", "Y*a_hat + 3*Kd*s", "term_coefficient", "Kd*s is multiplied by 3"),
    ],
)
def test_one_term_of_the_law_off_by_a_factor_is_named(law, answer, kind, said):
    verdict = judge_law(law, answer)
    assert verdict["mistakes"] == [kind] and said in verdict["feedback_ascii"], verdict


def test_a_wrong_answer_no_mistake_explains_is_wrong():
    verdict = judge_law("computed-torque", "M*(ddq_d + Kd*de + Kp*e) + c + g + Kp*e")
    assert not verdict["correct"] and verdict["mistakes"] == ["wrong"]


@pytest.mark.parametrize(
    ("answer", "said"),
    [
        ("3", "a number"),
        ("M", "a matrix"),
        ("e*e", "no power"),
        ("M + e", "different shapes"),
        ("sin(q)", "numbers only"),
    ],
)
def test_an_answer_without_a_torque_vector_says_why(answer, said):
    verdict = judge_law("pd-gravity", answer)
    assert verdict["mistakes"] == ["shape"] and said in verdict["feedback_ascii"]


def test_unknown_names_and_laws_are_refused():
    with pytest.raises(AnswerSyntaxError) as caught:
        judge_law("pd-gravity", "Kp*e - Kd*dq + gravity")
    assert caught.value.rule == "unknown_name" and "g_d" in caught.value.allowed
    with pytest.raises(control_law.UnknownLaw):
        judge_law("bang-bang", "Kp*e")


def test_a_fixed_n_gives_instances_of_that_size():
    verdict = judge_law("passivity", WRITTEN["passivity"], n=5)
    assert verdict["correct"] and verdict["checks"]["numeric"]["sizes"] == [5]


# -- random equivalent rewritings: reorder, distribute, expand the definitions, scale and unscale ----

# Each law as a sum of (left factors, vector) terms; a left factor list multiplies from the left.
TERMS = {
    "computed-torque": [(["M"], "ddq_d"), (["M", "Kd"], "de"), (["M", "Kp"], "e"), ([], "c"), ([], "g")],
    "computed-torque-cartesian": [
        (["M", "J^-1"], "ddx_d"),
        (["M", "J^-1", "Kd"], "de_x"),
        (["M", "J^-1", "Kp"], "e_x"),
        (["-M", "J^-1", "dJ"], "dq"),
        ([], "c"),
        ([], "g"),
    ],
    "pd-gravity": [(["Kp"], "e"), (["-Kd"], "dq"), ([], "g")],
    "pd-constant-gravity": [(["Kp"], "e"), (["-Kd"], "dq"), ([], "g_d")],
    "pd-feedforward": [(["M_d"], "ddq_d"), ([], "c_d"), ([], "g_d"), (["Kp"], "e"), (["Kd"], "de")],
    "passivity": [(["M"], "ddq_r"), (["C"], "dq_r"), ([], "g"), (["Kd"], "s")],
    "adaptive": [(["Y"], "a_hat"), (["Kd"], "s")],
}
DEFINITIONS = {
    "e": "(q_d - q)",
    "de": "(dq_d - dq)",
    "c": "C*dq",
    "dq_r": "(dq_d + Lambda*e)",
    "ddq_r": "(ddq_d + Lambda*de)",
    "s": "(dq_r - dq)",
    "e_x": "(x_d - x)",
    "de_x": "(dx_d - J*dq)",
}


@st.composite
def rewriting(draw, law: str) -> str:
    terms = [(list(factors), vector) for factors, vector in TERMS[law]]
    written = []
    for factors, vector in terms:
        if vector in DEFINITIONS and draw(st.booleans()):
            vector = DEFINITIONS[vector]
        if draw(st.booleans()):
            k = draw(st.integers(2, 5))
            factors = [f"{k}", *factors, f"1/{k}"] if not factors or draw(st.booleans()) else factors
        written.append("*".join([*factors, vector]).replace("*1/", "/"))
    order = draw(st.permutations(range(len(written))))
    written = [written[i] for i in order]
    inside = [w[2:] for w in written if w.startswith("M*")]
    if law == "computed-torque" and inside and draw(st.booleans()):  # M taken out of its terms again
        written = [w for w in written if not w.startswith("M*")] + [f"M*({' + '.join(inside)})"]
    return " + ".join(written).replace("+ -", "- ")


@pytest.mark.parametrize("law", list(LAWS))
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_random_equivalent_rewritings_are_right(law, data):
    answer = data.draw(rewriting(law))
    verdict = judge_law(law, answer)
    assert verdict["correct"], (answer, verdict)


# -- the table against the engine: the same numbers, the same torque ---------------------------------


def _coriolis_matrix(p, q, dq) -> np.ndarray:
    """C(q, dq) column by column, C e_j, from the plant's polarization."""
    return np.column_stack([p.coriolis(q, dq, unit) for unit in np.eye(p.n)])


def _same(law: str, values: dict, engine: np.ndarray) -> None:
    assert np.allclose(torque(law, values), engine, rtol=1e-9, atol=1e-9), law


@pytest.mark.parametrize("preset", ["2R", "3R"])
def test_the_table_and_the_engine_give_the_same_torque(preset):
    """Each law of the table and app.robots.control's law of that name, on one robot's numbers."""
    d = robots.robot(preset)
    assert not d.friction  # the engine's n(q, dq) is c + g here, as the table's laws have it
    p = plant(d)
    Y = regressor(robots.dynamics(d), d, p.values)
    a = Y.coefficients(p.values)
    rng = np.random.default_rng(7)
    n = p.n
    none = np.zeros(0)
    for _ in range(5):
        q, dq, q_d, dq_d, ddq_d = (rng.normal(size=n) for _ in range(5))
        Kp, Kd, Lambda = (gain_matrix(A @ A.T + np.eye(n), n, "K") for A in rng.normal(size=(3, n, n)))
        values = control_law.consistent(
            {
                "q": q,
                "dq": dq,
                "q_d": q_d,
                "dq_d": dq_d,
                "ddq_d": ddq_d,
                "M": p.M(q),
                "C": _coriolis_matrix(p, q, dq),
                "g": p.g(q),
                "M_d": p.M(q_d),
                "c_d": p.c(q_d, dq_d),
                "g_d": p.g(q_d),
                "Kp": Kp,
                "Kd": Kd,
                "Lambda": Lambda,
            }
        )
        assert np.allclose(values["c"], p.c(q, dq), rtol=1e-7, atol=1e-9)  # the polarization's C holds
        tracking = Reference(lambda _t, x=q_d: x, lambda _t, x=dq_d: x, lambda _t, x=ddq_d: x)
        _same("computed-torque", values, computed_torque(p, tracking, Kp, Kd).torque(0.0, q, dq, none))
        _same("pd-feedforward", values, pd_feedforward(p, tracking, Kp, Kd, q).torque(0.0, q, dq, none))
        _same("passivity", values, passivity(p, tracking, Lambda, Kd, q).torque(0.0, q, dq, none))
        law = adaptive(p, Y, tracking, Lambda, Kd, np.eye(len(a)), a, q)
        # with the true coefficients a, Y_r a is the model's M ddq_r + C dq_r + g: adaptive is passivity
        _same("passivity", values, law.torque(0.0, q, dq, a))
        a_hat = rng.normal(size=len(a))
        Yr = Y.slotine_li(q, dq, values["dq_r"], values["ddq_r"])
        _same("adaptive", {**values, "Y": Yr, "a_hat": a_hat}, law.torque(0.0, q, dq, a_hat))
        held = control_law.consistent({**values, "dq_d": np.zeros(n), "ddq_d": np.zeros(n)})
        at_rest = Reference(lambda _t, x=q_d: x, lambda _t: np.zeros(n), lambda _t: np.zeros(n))
        _same("pd-gravity", held, pd_gravity(p, at_rest, Kp, Kd, q).torque(0.0, q, dq, none))
        _same("pd-constant-gravity", held, pd_constant_gravity(p, q_d, Kp, Kd, q).torque(0.0, q, dq, none))


@pytest.mark.parametrize(("preset", "components"), [("2R", ("x", "y")), ("3R-spatial", ("x", "y", "z"))])
def test_the_cartesian_law_of_the_table_and_the_engine_give_the_same_torque(preset, components):
    d = robots.robot(preset)
    p, c = plant(d), chain(d)
    task = cartesian_task(c, components)
    rng = np.random.default_rng(11)
    n = p.n
    for _ in range(5):
        q, dq = rng.normal(size=n), rng.normal(size=n)
        x_d, dx_d, ddx_d = (rng.normal(size=n) for _ in range(3))
        Kp, Kd = (gain_matrix(A @ A.T + np.eye(n), n, "K") for A in rng.normal(size=(2, n, n)))
        state = evaluate_task(c, task, q, dq)
        # the law reads dJ only through dJ*dq: a matrix with that product stands in for dJ/dt
        dJ = np.outer(state.dJdq, dq) / (dq @ dq)
        values = {
            "q": q,
            "dq": dq,
            "q_d": q,
            "dq_d": dq,
            "ddq_d": dq,
            "M": p.M(q),
            "C": _coriolis_matrix(p, q, dq),
        }
        values |= {"g": p.g(q), "Lambda": np.eye(n), "J": state.J, "dJ": dJ, "x": state.value}
        values |= {"x_d": x_d, "dx_d": dx_d, "ddx_d": ddx_d, "Kp": Kp, "Kd": Kd}
        reference = TaskReference(lambda _t, a=x_d: a, lambda _t, a=dx_d: a, lambda _t, a=ddx_d: a)
        engine = computed_torque_cartesian(p, c, task, reference, Kp, Kd).torque(0.0, q, dq, np.zeros(0))
        _same("computed-torque-cartesian", control_law.consistent(values), engine)


TOKENS = [
    *control_law.NAMES,
    "pi",
    "2",
    "0",
    "1e9",
    "0.5",
    "+",
    "-",
    "*",
    "/",
    "^",
    "^-1",
    "(",
    ")",
    "sin(",
    "sqrt(",
]


@settings(max_examples=100, deadline=None)
@given(st.lists(st.sampled_from(TOKENS), min_size=1, max_size=30))
def test_any_text_of_the_grammar_is_a_verdict_or_a_syntax_error(tokens):
    """Never another exception (a 500): a product, power or function of no meaning is a 'shape' verdict."""
    try:
        verdict = judge_law("computed-torque", " ".join(tokens))
    except AnswerSyntaxError:
        return
    assert isinstance(verdict["correct"], bool) and verdict["feedback"]
