"""Each redundancy scheme against its defining property, on random Jacobians and states (independent routes:
KKT systems, numpy lstsq, scipy's LP and finite differences)."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from app.robots.redundancy import dynamic, inverses, objectives, priority, reduced_gradient, sns

FAST = settings(max_examples=80, deadline=None)


@st.composite
def jacobians(draw, min_rows=1, max_rows=4, min_extra=0, max_joints=7):
    """A random m x n matrix (m <= n) with entries in [-2, 2], and a vector of m."""
    m = draw(st.integers(min_rows, max_rows))
    n = draw(st.integers(max(m + min_extra, 1), max(max_joints, m + min_extra)))
    entries = st.integers(-200, 200).map(lambda k: k / 100)
    J = np.array(draw(st.lists(entries, min_size=m * n, max_size=m * n))).reshape(m, n)
    dr = np.array(draw(st.lists(entries, min_size=m, max_size=m)))
    return J, dr


def _vector(draw, n, low=-2.0, high=2.0):
    return (
        np.array(draw(st.lists(st.integers(int(low * 100), int(high * 100)), min_size=n, max_size=n))) / 100
    )


def kkt(W, J, dr, dq0=None):
    """argmin (dq - dq0)^T W (dq - dq0) subject to J dq = dr, from the KKT linear system."""
    m, n = J.shape
    dq0 = np.zeros(n) if dq0 is None else dq0
    A = np.block([[W, J.T], [J, np.zeros((m, m))]])
    return np.linalg.solve(A, np.concatenate([W @ dq0, dr]))[:n]


def full_row_rank(J):
    return np.linalg.matrix_rank(J, tol=1e-6) == J.shape[0] and np.linalg.svd(J, compute_uv=False)[-1] > 1e-3


@FAST
@given(jacobians())
def test_pseudoinverse_is_the_minimum_norm_solution(case):
    J, dr = case
    dq = inverses.pseudoinverse(J, dr)
    assert np.allclose(dq, np.linalg.lstsq(J, dr, rcond=None)[0], atol=1e-8)  # least squares, least norm
    if full_row_rank(J):
        assert np.allclose(J @ dq, dr, atol=1e-9)
        assert np.allclose(dq, kkt(np.eye(J.shape[1]), J, dr), atol=1e-8)


@FAST
@given(jacobians(), st.data())
def test_weighted_pseudoinverse_minimizes_the_weighted_norm(case, data):
    J, dr = case
    assume(full_row_rank(J))
    n = J.shape[1]
    L = _vector(data.draw, n * n, -1, 1).reshape(n, n)
    W = L @ L.T + 0.5 * np.eye(n)  # any positive definite weight, as M(q)
    dq = inverses.weighted_pseudoinverse(J, dr, W)
    assert np.allclose(J @ dq, dr, atol=1e-8)
    assert np.allclose(dq, kkt(W, J, dr), atol=1e-7)


def test_weighted_pseudoinverse_refuses_a_rank_deficient_task():
    with pytest.raises(inverses.SingularError):
        inverses.weighted_pseudoinverse(np.array([[1.0, 2.0], [2.0, 4.0]]), np.ones(2), np.eye(2))


@FAST
@given(jacobians())
def test_projector_is_idempotent_symmetric_and_annihilated_by_J(case):
    J, _ = case
    P = inverses.projector(J)
    assert np.allclose(P @ P, P, atol=1e-9)
    assert np.allclose(P, P.T, atol=1e-9)
    assert np.allclose(J @ P, 0, atol=1e-9)
    assert np.trace(P) == pytest.approx(J.shape[1] - np.linalg.matrix_rank(J), abs=1e-6)


@FAST
@given(jacobians(), st.data())
def test_null_space_projection_is_the_solution_nearest_dq0(case, data):
    J, dr = case
    assume(full_row_rank(J))
    dq0 = _vector(data.draw, J.shape[1])
    dq = inverses.null_space_projection(J, dr, dq0)
    assert np.allclose(J @ dq, dr, atol=1e-8)
    assert np.allclose(dq, kkt(np.eye(J.shape[1]), J, dr, dq0), atol=1e-8)


@FAST
@given(jacobians(), st.integers(1, 100))
def test_damped_least_squares_is_the_regularized_least_squares(case, mu100):
    J, dr = case
    mu = mu100 / 100
    n = J.shape[1]
    dq = inverses.damped_least_squares(J, dr, mu)
    stacked = np.linalg.lstsq(np.vstack([J, mu * np.eye(n)]), np.concatenate([dr, np.zeros(n)]), rcond=None)[
        0
    ]
    assert np.allclose(dq, stacked, atol=1e-8)
    assert np.linalg.norm(dq) <= np.linalg.norm(dr) / (2 * mu) + 1e-9  # bounded, singular or not


def test_damped_least_squares_stays_bounded_where_the_pseudoinverse_blows_up():
    """Near a singularity (a small singular value eps) J# dr grows as 1/eps; DLS does not."""
    norms = []
    for eps in (1e-2, 1e-4, 1e-6):
        J = np.array([[1.0, 0.0, 0.0], [0.0, eps, 0.0]])
        dr = np.array([0.0, 1.0])
        norms.append(
            (
                np.linalg.norm(inverses.pseudoinverse(J, dr)),
                np.linalg.norm(inverses.damped_least_squares(J, dr, 0.1)),
            )
        )
    assert norms[-1][0] > 1e5 and all(d <= 1 / (2 * 0.1) + 1e-12 for _, d in norms)


def test_manipulability_damping_is_zero_away_from_singularities():
    J = np.eye(2)
    assert inverses.manipulability(J) == pytest.approx(1.0)
    assert inverses.manipulability_damping(J, 0.5, 0.1) == 0.0
    assert inverses.manipulability_damping(np.diag([1.0, 0.01]), 0.5, 0.1) == pytest.approx(0.5 * (1 - 0.1))


@st.composite
def two_tasks(draw, compatible: bool):
    n = draw(st.integers(3, 7))
    m1 = draw(st.integers(1, n - 1))
    m2 = draw(st.integers(1, n - m1)) if compatible else draw(st.integers(n - m1 + 1, n))
    J1 = _vector(draw, m1 * n).reshape(m1, n)
    J2 = _vector(draw, m2 * n).reshape(m2, n)
    return J1, J2, _vector(draw, m1), _vector(draw, m2)


@FAST
@given(two_tasks(compatible=True))
def test_task_priority_meets_both_tasks_when_compatible(case):
    J1, J2, r1, r2 = case
    assume(full_row_rank(np.vstack([J1, J2])))
    for dq in (priority.task_priority([J1, J2], [r1, r2]).dq, priority.reverse_priority([J1, J2], [r1, r2])):
        assert np.allclose(J1 @ dq, r1, atol=1e-7)
        assert np.allclose(J2 @ dq, r2, atol=1e-7)
    augmented = priority.task_augmentation([J1, J2], [r1, r2])
    assert not augmented.algorithmic_singularity
    assert np.allclose(np.vstack([J1, J2]) @ augmented.dq, np.concatenate([r1, r2]), atol=1e-7)


@FAST
@given(two_tasks(compatible=False))
def test_lower_priority_task_in_least_squares_when_in_conflict(case):
    J1, J2, r1, r2 = case
    assume(full_row_rank(J1))
    n = J1.shape[1]
    result = priority.task_priority([J1, J2], [r1, r2])
    assert np.allclose(J1 @ result.dq, r1, atol=1e-7)  # the primary task, exactly
    # the best task-2 error over every dq meeting task 1 (dq = J1# r1 + N z, N a null-space basis)
    N = np.linalg.svd(J1)[2][J1.shape[0] :].T
    base = np.linalg.pinv(J1) @ r1
    sigma = np.linalg.svd(J2 @ N, compute_uv=False)
    assume(not np.any((sigma > 1e-10) & (sigma < 1e-3)))  # clearly of full rank, or clearly not
    A = np.where(np.abs(J2 @ N) < 1e-12, 0.0, J2 @ N)  # round-off of an exact zero is no direction
    z = np.linalg.lstsq(A, r2 - J2 @ base, rcond=None)[0]
    best = np.linalg.norm(J2 @ (base + N @ z) - r2)
    assert np.linalg.norm(J2 @ result.dq - r2) == pytest.approx(best, abs=1e-7)
    reverse = priority.reverse_priority([J1, J2], [r1, r2])
    assert np.allclose(J1 @ reverse, r1, atol=1e-7)
    assert np.linalg.norm(J2 @ reverse - r2) == pytest.approx(best, abs=1e-6)
    assert priority.task_augmentation([J1, J2], [r1, r2]).algorithmic_singularity == (
        np.linalg.matrix_rank(np.vstack([J1, J2])) < np.linalg.matrix_rank(J1) + np.linalg.matrix_rank(J2)
    )
    assert n == result.projectors[0].shape[0]


@FAST
@given(st.data())
def test_three_tasks_by_priority(data):
    n = data.draw(st.integers(4, 7))
    sizes = [data.draw(st.integers(1, 2)) for _ in range(3)]
    Js = [_vector(data.draw, m * n).reshape(m, n) for m in sizes]
    rs = [_vector(data.draw, m) for m in sizes]
    assume(full_row_rank(Js[0]))
    compatible = sum(sizes) <= n and full_row_rank(np.vstack(Js))
    for dq in (priority.task_priority(Js, rs).dq, priority.reverse_priority(Js, rs)):
        assert np.allclose(Js[0] @ dq, rs[0], atol=1e-7)
        if compatible:
            for J, r in zip(Js, rs, strict=True):
                assert np.allclose(J @ dq, r, atol=1e-6)


def test_algorithmic_singularity_of_two_conflicting_tasks():
    J1, J2 = np.array([[1.0, 1.0, 0.0]]), np.array([[2.0, 2.0, 0.0]])
    augmented = priority.task_augmentation([J1, J2], [np.ones(1), np.ones(1)])
    assert augmented.algorithmic_singularity and augmented.rank == 1
    assert priority.task_priority([J1, J2], [np.ones(1), np.ones(1)]).algorithmic_singularities == [True]


def max_scale(J, dr, low, high):
    """The largest s in [0, 1] with J dq = s dr inside the bounds, by scipy's LP (the independent route)."""
    m, n = J.shape
    A_eq = np.hstack([J, -dr[:, None]])
    bounds = [(lo, hi) for lo, hi in zip(low, high, strict=True)] + [(0, 1)]
    c = np.zeros(n + 1)
    c[-1] = -1
    result = linprog(c, A_eq=A_eq, b_eq=np.zeros(m), bounds=bounds, method="highs")
    return result.x[-1] if result.success else 0.0


@settings(max_examples=150, deadline=None)
@given(jacobians(max_rows=3, min_extra=1), st.data())
def test_sns_never_exceeds_a_bound_and_scales_only_when_infeasible(case, data):
    J, dr = case
    assume(full_row_rank(J))
    n = J.shape[1]
    high = _vector(data.draw, n, 0.1, 2.0)
    low = -_vector(data.draw, n, 0.1, 2.0)
    result = sns.sns(J, 3 * dr, low, high)
    dq = result.dq
    assert np.all(dq <= high + 1e-9) and np.all(dq >= low - 1e-9)
    s_best = max_scale(J, 3 * dr, low, high)
    assert np.allclose(J @ dq, result.scale * 3 * dr, atol=1e-7)
    if s_best < 1 - 1e-9:  # no feasible solution: the task is scaled, never beyond what is possible
        assert result.scale < 1
    assert result.scale <= s_best + 1e-7
    plain = np.linalg.pinv(J) @ (3 * dr)
    if np.all(plain <= high) and np.all(plain >= low):  # nothing to saturate: the pseudoinverse itself
        assert result.scale == 1.0 and result.saturated == [] and np.allclose(dq, plain)
    assert all(
        dq[i - 1] == pytest.approx(low[i - 1]) or dq[i - 1] == pytest.approx(high[i - 1])
        for i in result.saturated
    )


# A feasible task (scipy's LP finds s = 1) that the greedy SNS scales to 0.972: saturating the most
# critical joint first is not optimal here; the optimal variant meets it.
GREEDY_SNS_CASE = (
    [
        [0.0, 0.0, 0.0, 0.83, -0.62, 0.78, -0.89],
        [0.83, 1.58, -0.75, -0.13, 0.0, 0.0, 0.88],
        [0.0, 0.0, -0.36, -1.15, 1.89, 0.0, 0.32],
    ],
    [-1.83, 1.68, 2.49],
    [-0.1, -0.1, -0.79, -0.9, -0.1, -0.1, -0.1],
    [0.1, 0.1, 0.1, 0.1, 0.48, 0.1, 0.83],
)


def test_optimal_sns_meets_the_feasible_task_where_greedy_saturation_scales_it():
    J, dr, low, high = (np.array(x) for x in GREEDY_SNS_CASE)
    assert max_scale(J, dr, low, high) == pytest.approx(1.0)
    assert sns.sns(J, dr, low, high).scale < 0.98  # the course's greedy algorithm
    result = sns.sns_optimal(J, dr, low, high)
    assert result.scale == pytest.approx(1.0)
    assert np.allclose(J @ result.dq, dr, atol=1e-9)
    assert np.all(result.dq <= high + 1e-12) and np.all(result.dq >= low - 1e-12)


def nearest_kkt_holds(J, dq, dq0, low, high, tol=1e-7):
    """The KKT conditions of min |dq - dq0|^2 subject to J dq = J dq (fixed) and the bounds: dq - dq0 =
    J^T lam + mu with mu = 0 for free joints, mu <= 0 at an upper bound, mu >= 0 at a lower one (by
    nonnegative least squares over the multipliers' signs: scipy's nnls, an independent route)."""
    from scipy.optimize import nnls

    n = J.shape[1]
    upper = np.flatnonzero(np.abs(dq - high) < 1e-9)
    lower = np.flatnonzero(np.abs(dq - low) < 1e-9)
    # variables: lam = lp - lm (free sign), -mu_upper >= 0, mu_lower >= 0
    columns = [J.T, -J.T, -np.eye(n)[:, upper], np.eye(n)[:, lower]]
    A = np.hstack(columns)
    _, residual = nnls(A, dq - dq0, maxiter=50 * A.shape[1])
    return residual <= tol * (1 + np.linalg.norm(dq - dq0))


@settings(max_examples=60, deadline=None)
@given(jacobians(max_rows=3, min_extra=0), st.data())  # a square task too: no joint to spare
def test_optimal_sns_scale_factor_is_the_linear_programs(case, data):
    """s of the optimal SNS = max s subject to J dq = s dr and the bounds, by scipy's LP (HiGHS), on random
    tasks; its command meets the scaled task within the bounds, nearest dq0 (the KKT conditions)."""
    J, dr = case
    assume(full_row_rank(J))
    n = J.shape[1]
    high = _vector(data.draw, n, 0.1, 2.0)
    low = -_vector(data.draw, n, 0.1, 2.0)
    dq0 = _vector(data.draw, n, -1.0, 1.0) if data.draw(st.booleans()) else np.zeros(n)
    result = sns.sns_optimal(J, 3 * dr, low, high, dq0)
    s_best = max_scale(J, 3 * dr, low, high)
    assert result.scale == pytest.approx(s_best, abs=1e-7)
    assert result.scale >= sns.sns(J, 3 * dr, low, high, dq0).scale - 1e-9  # never below the greedy one
    dq = result.dq
    assert np.all(dq <= high + 1e-9) and np.all(dq >= low - 1e-9)
    assert np.allclose(J @ dq, result.scale * 3 * dr, atol=1e-7)
    assert nearest_kkt_holds(J, dq, dq0, low, high)
    plain = np.linalg.pinv(J) @ (3 * dr) + (np.eye(n) - np.linalg.pinv(J) @ J) @ dq0
    if np.all(plain <= high) and np.all(plain >= low):  # nothing to saturate: the null-space solution itself
        assert np.allclose(dq, plain, atol=1e-8) and result.saturated == []


def test_sns_saturates_the_joint_the_pseudoinverse_pushes_too_far():
    J = np.array([[1.0, 1.0, 1.0]])
    result = sns.sns(J, np.array([1.5]), [-1, -1, -0.2], [1, 1, 0.2])
    assert result.saturated == [3] and result.scale == 1.0
    assert np.allclose(result.dq, [0.65, 0.65, 0.2])  # the rest of the task shared by joints 1, 2
    assert not np.all(np.abs(inverses.pseudoinverse(J, np.array([1.5]))) <= [1, 1, 0.2])


def test_task_scaling_factor():
    s, joint = sns.task_scaling_factor(
        np.array([2.0, -1.0]), np.zeros(2), np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    )
    assert s == pytest.approx(0.5) and joint == 0


@FAST
@given(st.floats(0.2, 2.9), st.floats(-3, 3))
def test_manipulability_gradient_by_differences_matches_the_2R_closed_form(q2, q1):
    """w = l1 l2 |sin q2| for a planar 2R: dw/dq1 = 0, dw/dq2 = l1 l2 cos q2 (0 < q2 < pi)."""
    l1, l2 = 0.7, 0.4

    def J(q):
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])

    H = lambda q: inverses.manipulability(J(q))  # noqa: E731
    grad = objectives.numeric_gradient(H, np.array([q1, q2]))
    assert grad == pytest.approx([0.0, l1 * l2 * np.cos(q2)], abs=1e-6)


@FAST
@given(st.data())
def test_joint_range_gradient_is_the_derivative(data):
    n = data.draw(st.integers(1, 6))
    q_min = _vector(data.draw, n, -3, -0.1)
    q_max = _vector(data.draw, n, 0.1, 3)
    q = _vector(data.draw, n, -3, 3)
    H = lambda x: objectives.joint_range(x, q_min, q_max)  # noqa: E731
    assert np.allclose(
        objectives.joint_range_gradient(q, q_min, q_max), objectives.numeric_gradient(H, q), atol=1e-6
    )


@FAST
@given(jacobians(max_rows=3, min_extra=1), st.data())
def test_reduced_gradient_meets_the_task_and_descends_along_it(case, data):
    J, dr = case
    assume(full_row_rank(J))
    n = J.shape[1]
    q_min, q_max = -np.ones(n), np.ones(n)
    q = _vector(data.draw, n, -0.9, 0.9)
    grad = objectives.joint_range_gradient(q, q_min, q_max)
    result = reduced_gradient.reduced_gradient(J, dr, grad, -1.0)
    assert np.allclose(J @ result.dq, dr, atol=1e-7)
    # the reduced gradient is H's derivative along the self-motions that move one non-basic joint
    basic = [j - 1 for j in result.basic]
    other = [j for j in range(n) if j not in basic]
    for k, j in enumerate(other):
        motion = np.zeros(n)
        motion[j] = 1.0
        motion[basic] = -np.linalg.solve(J[:, basic], J[:, [j]])[:, 0]
        assert np.allclose(J @ motion, 0, atol=1e-9)
        H = lambda t, motion=motion: objectives.joint_range(q + t * motion, q_min, q_max)  # noqa: E731
        assert result.reduced_gradient[k] == pytest.approx((H(1e-6) - H(-1e-6)) / 2e-6, abs=1e-6)


@FAST
@given(jacobians(max_rows=3, min_extra=1), st.data())
def test_acceleration_level_is_the_nearest_acceleration_to_ddq0(case, data):
    J, a = case
    assume(full_row_rank(J))
    ddq0 = _vector(data.draw, J.shape[1])
    ddq = dynamic.acceleration_resolution(J, a, ddq0)
    assert np.allclose(ddq, kkt(np.eye(J.shape[1]), J, a, ddq0), atol=1e-8)


@FAST
@given(jacobians(max_rows=3, min_extra=1), st.data(), st.sampled_from(dynamic.WEIGHTS))
def test_minimum_torque_norms_against_a_kkt_solve(case, data, weight):
    """min tau^T W tau subject to J M^-1 (tau - n) = a, W = I, M^-1, M^-2, by the KKT system in tau."""
    J, a = case
    assume(full_row_rank(J))
    n = J.shape[1]
    L = _vector(data.draw, n * n, -1, 1).reshape(n, n)
    M = L @ L.T + 0.5 * np.eye(n)
    n_term = _vector(data.draw, n)
    out = dynamic.minimum_torque(J, a, M, n_term, weight)
    M_inv = np.linalg.inv(M)
    W = {"identity": np.eye(n), "inverse-inertia": M_inv, "inverse-inertia-squared": M_inv @ M_inv}[weight]
    B = J @ M_inv
    tau = kkt(W, B, a + B @ n_term)
    assert np.allclose(out.tau, tau, atol=1e-6 * max(1, np.abs(tau).max()))
    assert np.allclose(J @ out.ddq, a, atol=1e-7)
    assert np.allclose(M @ out.ddq + n_term, out.tau, atol=1e-7)
    if weight == "inverse-inertia-squared":  # the known closed form: ddq = J# a - (I - J# J) M^-1 n
        J_pinv = np.linalg.pinv(J)
        assert np.allclose(out.ddq, J_pinv @ a - (np.eye(n) - J_pinv @ J) @ M_inv @ n_term, atol=1e-7)


def test_sns_on_a_seven_joint_chain_that_saturates_until_the_task_must_be_scaled():
    """A 3 x 7 task beyond the bounds: joints saturate one by one until the rest cannot carry the task."""
    J = np.random.default_rng(7).uniform(-1, 1, (3, 7))
    dr, low, high = np.array([2.0, -1.5, 1.0]), -0.5 * np.ones(7), 0.5 * np.ones(7)
    result = sns.sns(J, dr, low, high)
    assert np.all(np.abs(result.dq) <= 0.5 + 1e-9)
    assert np.allclose(J @ result.dq, result.scale * dr, atol=1e-9)
    assert 0 < result.scale < 1 and result.scale <= max_scale(J, dr, low, high) + 1e-9
