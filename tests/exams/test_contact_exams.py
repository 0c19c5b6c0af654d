"""The type contact-force-control (the seed's Ex. 4) by independent routes: its rest point and contact
force against a closed loop written here (the law of the printed solution with J from the symbolic
tool point, on the one integrator), the balance of forces at the wall, the exam stack's Ex. 4, and a slanted wall
on the 2R preset; its refusals name the field where the lecturer wrote it."""

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.exams import check, format, solve, types
from app.exercises import ex4
from app.exercises.rp import Robot
from app.robots.control.interaction import tool_space
from app.robots.control.laws import Law
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.field_error import FieldError
from tests.exams.conftest import HEAD

KIND = "contact-force-control"


def _row(solution, start: str) -> tuple[float, ...]:
    return next(r for r in solution.rows if r.label.startswith(start)).values


@pytest.fixture(scope="module")
def seed():
    """The seed exam's Ex. 4 as written in its folder, and the type's answer to it."""
    ex = next(e for e in format.read(check.CONTENT / "2024-09-19").exercises if e.id == "4")
    assert ex.type == KIND and ex.solvable
    return ex, solve.job(ex.type, ex.parameters, ex.robot)


def _tool(d: robots.Description):
    """x(q), J(q) and J-dot(q, dq) dq of the tool in the plane, from the symbolic derivation's tool point
    (not the engine's numeric chain), differentiated by sympy."""
    m = robots.model(d)
    q, dq = sp.Matrix(m.q), sp.Matrix(m.dq)
    x = sp.Matrix(m.tool[:2]).subs({s: d.values[s.name] for s in m.parameters})
    J = x.jacobian(q)
    dJdq = (J * dq).jacobian(q) * dq
    return tuple(sp.lambdify((*m.q, *m.dq), e, "numpy") for e in (x, J, dJdq))


def _printed_loop(d: robots.Description, p: types.ContactForceControl, T: float):
    """Eqs. (6)-(8) of the printed solution on a wall x = x_E (normal -x): the tool's x(T) and the
    wall's push there, integrated by the one integrator."""
    robot = plant(d)
    X, J_, dJdq_ = _tool(d)
    xE, yE = p.x_E
    Ke, De = p.wall.stiffness, p.wall.damping

    def state(q, dq):
        args = (*q, *dq)
        x, J = np.ravel(X(*args)), np.asarray(J_(*args), dtype=float)
        v = J @ dq
        depth = x[0] - xE
        F = np.array([-max(0.0, Ke * depth + De * v[0]) if depth > 0 else 0.0, 0.0])
        return x, J, v, np.ravel(dJdq_(*args)), F

    def torque(_t, q, dq, _z):
        x, J, v, dJdq, F = state(q, dq)
        a = np.array(
            [(p.K_d * (xE - x[0]) - p.D_d * v[0] + p.F_d) / p.M_d, p.K_P * (yE - x[1]) - p.K_D * v[1]]
        )
        return robot.M(q) @ np.linalg.solve(J, a - dJdq) + robot.bias(q, dq) - J.T @ F

    def external(_t, q, dq):
        _, J, _, _, F = state(q, dq)
        return J.T @ F

    out = simulate(robot, Law(torque, 100.0), p.q0, p.dq0, T, 3, external, omega=np.sqrt(Ke / 2.0))
    x, _, _, _, F = state(out.q[-1], out.dq[-1])
    return x, -F[0]


def test_the_seed_ex4_rest_point_and_force_are_the_end_of_the_printed_loop_and_balance_at_the_wall(seed):
    ex, out = seed
    p = ex.parameters
    x_rest, f = np.array(_row(out, "rest point x̄")), _row(out, "the wall's force at rest K_e")[0]
    x_end, push = _printed_loop(robots.robot(ex.robot), p, p.T)
    assert x_rest == pytest.approx(x_end, abs=1e-6)
    assert f == pytest.approx(push, rel=1e-5)
    # at rest the target's spring carries F_d (eq. (2) with x' = x'' = 0), the tool is at the set height
    # (eq. (3)), and the wall pushes back with its stiffness times the penetration
    xE, yE = p.x_E
    assert p.K_d * (x_rest[0] - xE) == pytest.approx(p.F_d, rel=1e-12) and x_rest[1] == pytest.approx(yE)
    assert f == pytest.approx(p.wall.stiffness * (x_rest[0] - xE), rel=1e-12)
    assert _row(out, "penetration")[0] == pytest.approx(x_rest[0] - xE, rel=1e-12)
    assert _row(out, "the wall's force at rest, as a vector") == pytest.approx((-f, 0.0), abs=1e-12)
    # the type's own simulation has come to rest there too
    assert _row(out, "tool at T") == pytest.approx(tuple(x_rest), abs=1e-6)
    assert _row(out, "the wall's force at T")[0] == pytest.approx(f, rel=1e-5)


def test_the_seed_ex4_figures_are_the_exam_stacks(seed):
    ex, out = seed
    p = ex.parameters
    gains = ex4.Gains(Md=p.M_d, Dd=p.D_d, Kd=p.K_d, KD=p.K_D, KP=p.K_P)
    task = ex4.Task(Fd=p.F_d, xE=p.x_E[0], yE=p.x_E[1])
    wall = ex4.Wall(stiffness=p.wall.stiffness, damping=p.wall.damping)
    eq = ex4.equilibrium(gains, task, wall)
    assert _row(out, "rest point x̄") == pytest.approx((eq.x, eq.y), abs=1e-12)
    assert _row(out, "the target's force at rest")[0] == pytest.approx(eq.impedance_force, rel=1e-12)
    assert _row(out, "the wall's force at rest K_e")[0] == pytest.approx(eq.wall_force, rel=1e-12)
    theirs = ex4.simulate(Robot(), gains, task, wall, p.q0, [0.0, 0.0], duration=p.T, dt=p.T / 4)
    assert _row(out, "joints at T") == pytest.approx(tuple(theirs.q[-1]), abs=1e-6)
    assert _row(out, "tool at T") == pytest.approx((theirs.x[-1], theirs.y[-1]), abs=1e-6)


def test_the_seed_ex4_shows_the_law_solved_by_sympy_and_the_printed_solutions_slip(seed):
    ex, out = seed
    notes = " ".join(out.notes)
    assert "τ = M(q) J⁻¹(q) (a − J̇(q) q̇) + c(q, q̇) + g(q) − Jᵀ(q) F" in notes
    assert "a_x = (-D_d ẋ + F_d - K_d x + K_d x_E)/M_d" in notes and "a_y = -K_D ẏ - K_P y + K_P y_E" in notes
    labels = " ".join(r.label for r in out.rows)
    assert "x̄ = F_d/K_d + x_E, ȳ = y_E" in labels and "= F_d K_e/K_d" in labels
    assert "not the contact force" in notes and ex.errata


def test_the_seed_ex4_jacobian_rate_is_the_printed_one(seed):
    _, out = seed
    (note,) = [n for n in out.notes if n.startswith("J̇(q, q̇)")]
    shown = sp.Matrix(
        [[sp.sympify(e) for e in row.split(", ")] for row in note.split("by rows: [")[1][:-2].split("; ")]
    )
    q1, q2, dq1, dq2, l1, l2 = sp.symbols("q1 q2 dq1 dq2 l1 l2")
    s1, c1 = sp.sin(q1), sp.cos(q1)
    printed = sp.Matrix(
        [
            [-(l1 * c1 + (q2 + l2) * s1) * dq1 + c1 * dq2, c1 * dq1],
            [(-l1 * s1 + (q2 + l2) * c1) * dq1 + s1 * dq2, s1 * dq1],
        ]
    )
    assert sp.simplify(shown - printed) == sp.zeros(2, 2)


def _slanted(**changes) -> types.ContactForceControl:
    """A wall crossing the 2R's workspace at a slant, the set point 2 mm in front of it."""
    d = robots.robot("2R")
    q0 = np.array([0.2, 1.5])
    x0 = tool_space(d).position(q0)
    n = np.array([-1.0, -0.5]) / np.hypot(1.0, 0.5)  # out of the wall, toward the tool
    point = x0 - 0.05 * n
    fields = {
        "wall": {"point": list(point), "normal": list(n), "stiffness": 3000.0, "damping": 10.0},
        "M_d": 1.5,
        "D_d": 50.0,
        "K_d": 400.0,
        "F_d": 8.0,
        "K_P": 150.0,
        "K_D": 25.0,
        "x_E": list(point + 0.002 * n),
        "q0": list(q0),
        "T": 1.0,
        "samples": 11,
    }
    return types.ContactForceControl.model_validate(fields | changes)


def test_on_the_2R_a_slanted_wall_rests_where_the_force_balance_says():
    p = _slanted()
    out = solve.job(KIND, p, "2R")
    n = np.asarray(p.wall.normal)
    # the target's spring carries F_d along -n; the wall's depth is that stretch less the 2 mm
    x_rest = np.asarray(p.x_E) - p.F_d / p.K_d * n
    depth = p.F_d / p.K_d - 0.002
    assert _row(out, "rest point x̄") == pytest.approx(tuple(x_rest), abs=1e-12)
    assert _row(out, "penetration")[0] == pytest.approx(depth, rel=1e-9)
    f = _row(out, "the wall's force at rest K_e")[0]
    assert f == pytest.approx(p.wall.stiffness * depth, rel=1e-9)
    assert _row(out, "the wall's force at rest, as a vector") == pytest.approx(tuple(f * n), rel=1e-9)
    assert _row(out, "tool at T") == pytest.approx(tuple(x_rest), abs=1e-6)
    assert _row(out, "the wall's force at T")[0] == pytest.approx(f, rel=1e-4)
    # the set point off the wall: the closed form keeps the wall's coordinate x_w
    assert "x_w" in " ".join(r.label for r in out.rows)


@pytest.mark.parametrize(
    ("changes", "robot", "field"),
    [
        ({"q0": [0.2, 1.5, 0.0]}, "2R", "q0"),
        ({"x_E": [0.1, 0.2, 0.3]}, "2R", "x_E"),
        ({"K_d": 400.0}, "3R", "robot"),
    ],
)
def test_a_request_the_type_cannot_solve_names_its_field(changes, robot, field):
    with pytest.raises(FieldError) as e:
        solve.job(KIND, _slanted(**changes), robot)
    assert e.value.field == field


CONTACT = """
[[exercise]]
id = "1"
title = "Wall"
statement = "ex1.md"
type = "contact-force-control"

[exercise.parameters]
M_d = 2.0
D_d = 60.0
K_d = 500.0
F_d = 5.0
K_P = 100.0
K_D = 20.0
x_E = [0.5, 0.5]
wall = { point = [0.5, 0.5], normal = [-1.0, 0.0], stiffness = 2000.0 }
q0 = [0.2, 1.5]
T = 1.0
samples = 3
"""


def test_rplab_exam_check_names_a_wall_of_the_wrong_size_at_its_line(exam_folder):
    assert check.mistakes(exam_folder(HEAD + CONTACT)) == []
    folder = exam_folder(HEAD + CONTACT.replace("point = [0.5, 0.5]", "point = [0.5, 0.5, 0.0]"))
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters.wall.point" and "2 entries" in m.rule
    lines = (folder / "exam.toml").read_text().splitlines()
    assert "wall = {" in lines[m.line - 1]
