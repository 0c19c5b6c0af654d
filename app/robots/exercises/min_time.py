"""Inverse dynamics along a path q(s), s = t/T, and the minimum motion time under torque bounds (Ex. 5's type).

With uniform time scaling, dq = q'(s)/T and ddq = q''(s)/T^2, and c is quadratic in
dq, so tau_i(s) = A_i(s) lam + g_i(s) with lam = 1/T^2, A = M(q) q'' + c(q, q'), which is
tau(q, q', q'') - g(q): inverse dynamics at T = 1, so any numeric model serves (app.robots.dynamics).
Gravity makes T* more than a 1/T^2 scaling: each (s, i) allows lam in an interval
(|A_i lam + g_i| <= tau_max,i), and the feasible lam are their intersection. T* is
1/sqrt of its largest lam, found on a dense grid and refined at the active
constraint by a bounded scalar minimization.

Joint friction adds a term in 1/T (viscous, F_v q'(s)/T) and one that time scaling leaves alone
(Coulomb, F_c sign(q'(s))): in u = 1/T, tau_i(s) = A_i u^2 + B_i u + C_i, and each (s, i) allows u
in up to two intervals (a parabola through the band |tau| <= tau_max). T* is 1/u* for the largest
u* in their intersection, found exactly on the grid (the parabolas' roots) and refined at the
binding constraint like the frictionless case.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from app import robots
from app.robots.description import Description
from app.robots.exercises.motion import Motion
from app.robots.field_error import FieldError
from app.robots.newton_euler import friction_coefficients
from app.workers import checkpoint

GRID = 2001


@dataclass(frozen=True)
class MinimumTime:
    """T* and where it binds; lam_max = 1/T*^2; None when no duration satisfies the bounds."""

    T_star: float | None
    saturating: list[dict]  # [{"joint": i (1-based), "s": s, "t": s T*, "tau": tau_i there}]
    slowest_T: float | None  # an upper bound on T when gravity alone needs a minimum speed (rare), else None
    reason: str | None


def _torque_parts(description: Description, path: Motion, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A(s) = M q'' + c(q, q') = tau(q, q', q'') - g(q), and g(s), each (len(s), n).

    Two inverse-dynamics calls of any numeric model (compiled, or Newton-Euler for a robot too
    large to derive): at the path's q, q', q'' and at rest.
    """
    checkpoint()  # an admitted request's time limit (app.robots.exercises.budget)
    f, values = robots.dynamics(description), description.values
    q, dq, ddq = path.at(s)
    g = f.g(q, values)
    return f.tau(q, dq, ddq, values) - g, g


def _refuse_unsmooth(path: Motion) -> None:
    """A path whose position jumps, velocity jumps or that runs to a pole has no finite torque: refused by joint."""
    path.refuse_jumps(0.0, 1.0)
    path.refuse_unbounded(np.linspace(0.0, 1.0, GRID))
    kink = path.first_kink(0.0, 1.0)
    if kink is not None:
        joint, where = kink
        raise FieldError(
            f"q[{joint}]",
            f"its velocity jumps at {path.variable} ≈ {where:.4g} (an abs() turning inside (0, 1)), so the "
            "acceleration and the torque there are impulsive and no finite bound holds: use a smooth path",
        )


def inverse_dynamics(description: Description, path: Motion, T: float, samples: int = 401) -> dict:
    """tau(t) along q(t/T) for t in [0, T]: M ddq + c + g at each sample (and q there)."""
    if not (np.isfinite(T) and 0 < T <= 1e4):
        raise FieldError("T", "the duration must be a number in (0, 10000] s")
    _refuse_unsmooth(path)
    s = np.linspace(0.0, 1.0, samples)
    if description.friction:  # friction scales as 1/T (viscous) or not at all (Coulomb): tau at T itself
        q, dq, ddq = path.at(s)
        tau = robots.dynamics(description).tau(q, dq / T, ddq / T**2, description.values)
        return {"t": s * T, "tau": tau, "q": q}
    A, g = _torque_parts(description, path, s)
    return {"t": s * T, "tau": A / T**2 + g, "q": path.at(s)[0]}


def _upper_bound(A, g, tau_max) -> np.ndarray:
    """Per sample and joint, the largest lam allowed (inf where none is imposed)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(A > 0, (tau_max - g) / A, np.where(A < 0, (-tau_max - g) / A, np.inf))
    return bound


def min_motion_time(description: Description, path: Motion, tau_max) -> MinimumTime:
    """T* = min T with |tau_i(t)| <= tau_max_i for every joint and instant, and the saturating joints."""
    tau_max = np.asarray(tau_max, dtype=float)
    if tau_max.shape != (description.n,) or not np.all(np.isfinite(tau_max)) or np.any(tau_max <= 0):
        raise FieldError("tau_max", f"{description.n} positive finite bounds, one per joint [N m or N]")
    _refuse_unsmooth(path)
    if description.friction:
        return _min_time_with_friction(description, path, tau_max)
    s = np.linspace(0.0, 1.0, GRID)
    A, g = _torque_parts(description, path, s)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(g))):
        raise FieldError("q", "the path or its derivatives are not finite on [0, 1]")
    over = np.abs(g) > tau_max
    if np.any(over & (np.abs(A) < 1e-12)):
        k, i = np.argwhere(over & (np.abs(A) < 1e-12))[0]
        return MinimumTime(
            None, [], None, f"gravity alone needs |tau{i + 1}| = {abs(g[k, i]):.4g} > bound at s = {s[k]:.3g}"
        )
    # lower bounds on lam exist only where gravity alone exceeds the bound
    with np.errstate(divide="ignore", invalid="ignore"):
        lower = np.where(A > 0, (-tau_max - g) / A, np.where(A < 0, (tau_max - g) / A, -np.inf))
    upper = _upper_bound(A, g, tau_max)
    lam_lo, lam_hi = max(0.0, float(lower.max())), float(upper.min())
    if lam_hi <= 0 or lam_lo > lam_hi:
        return MinimumTime(None, [], None, "no duration satisfies the bounds: gravity alone exceeds them")
    if not np.isfinite(lam_hi):
        return MinimumTime(0.0, [], None, "the path needs no torque beyond gravity: any T > 0 works")
    lam_hi, saturating = _refine(description, path, tau_max, upper, s, lam_hi)
    T_star = 1.0 / np.sqrt(lam_hi)
    for entry in saturating:
        entry["t"] = entry["s"] * T_star
    slowest = 1.0 / np.sqrt(lam_lo) if lam_lo > 0 else None
    return MinimumTime(float(T_star), saturating, slowest, None)


def _refine(description, path, tau_max, upper, s, lam_hi) -> tuple[float, list[dict]]:
    """Sharpen the binding minima of the upper bounds between grid points; report the saturating joints."""
    best, saturating = lam_hi, []
    step = s[1] - s[0]
    for i in range(upper.shape[1]):
        column = upper[:, i]
        padded = np.concatenate([[np.inf], column, [np.inf]])
        minima = [
            k for k in range(len(column)) if padded[k + 1] <= padded[k] and padded[k + 1] <= padded[k + 2]
        ]
        for k in [k for k in minima if column[k] <= lam_hi * (1 + 1e-3)][:10]:

            def bound(x: float, i=i) -> float:
                A, g = _torque_parts(description, path, np.array([x]))
                return float(_upper_bound(A, g, tau_max)[0, i])

            lo, hi = max(0.0, s[k] - step), min(1.0, s[k] + step)
            result = minimize_scalar(bound, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
            x, value = (result.x, result.fun) if result.fun < column[k] else (s[k], column[k])
            saturating.append({"joint": i + 1, "s": float(x), "lam": float(value)})
            best = min(best, float(value))
    saturating = [e for e in saturating if e["lam"] <= best * (1 + 1e-6)]
    T = 1 / np.sqrt(best)
    for e in saturating:
        A, g = _torque_parts(description, path, np.array([e["s"]]))
        e["tau"] = float((A[0] / T**2 + g[0])[e["joint"] - 1])
        del e["lam"]
    return best, saturating


Intervals = list[tuple[float, float]]


def _friction_terms(description: Description, path: Motion, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """A, B, C of tau(s) = A u^2 + B u + C, u = 1/T, each (len(s), n): A = M q'' + c(q, q'), B = F_v q',
    C = g + F_c sign(q') (a joint at rest at s has no Coulomb term, as the model's sign(0) = 0).

    The model's tau at T = 1 less g is A + B + F_c sign(q'): A is what is left of it.
    """
    at_one, g = _torque_parts(description, path, s)
    viscous, coulomb = friction_coefficients(description, description.numeric_values())
    dq = path.at(s)[1]
    B, F_c = viscous * dq, coulomb * np.sign(dq)
    return at_one - B - F_c, B, g + F_c


def _band(a: float, b: float, c: float, tau: float) -> Intervals:
    """The u >= 0 with |a u^2 + b u + c| <= tau, as closed disjoint intervals (the last may end at inf)."""
    cuts = {0.0}
    for level in (tau, -tau):
        cuts |= {u for u in _roots(a, b, c - level) if u > 0}
    points = sorted(cuts)
    ends = [*points[1:], math.inf]
    out: Intervals = []
    for lo, hi in zip(points, ends, strict=True):
        mid = lo + 1.0 if hi == math.inf else 0.5 * (lo + hi)
        if abs((a * mid + b) * mid + c) <= tau:
            if out and out[-1][1] == lo:
                out[-1] = (out[-1][0], hi)
            else:
                out.append((lo, hi))
    if not out and abs(c) <= tau:
        out.append((0.0, 0.0))  # only at rest speed: a degenerate band touching u = 0
    return out


def _roots(a: float, b: float, c: float) -> list[float]:
    """The real roots of a u^2 + b u + c (of the line where a = 0), stably."""
    if a == 0.0:
        return [] if b == 0.0 else [-c / b]
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    q = -0.5 * (b + math.copysign(root, b))
    return [q / a, c / q] if q != 0.0 else [0.0]


def _intersect(x: Intervals, y: Intervals) -> Intervals:
    out: Intervals = []
    for a0, a1 in x:
        for b0, b1 in y:
            lo, hi = max(a0, b0), min(a1, b1)
            if lo <= hi:
                out.append((lo, hi))
    return out


def _min_time_with_friction(description: Description, path: Motion, tau_max: np.ndarray) -> MinimumTime:
    """T* = 1/u* over the intersection of every sample's and joint's band (module docstring)."""
    s = np.linspace(0.0, 1.0, GRID)
    A, B, C = _friction_terms(description, path, s)
    if not all(np.all(np.isfinite(x)) for x in (A, B, C)):
        raise FieldError("q", "the path or its derivatives are not finite on [0, 1]")
    feasible: Intervals = [(0.0, math.inf)]
    for k in range(len(s)):
        if k % 256 == 0:
            checkpoint()
        for i in range(description.n):
            feasible = _intersect(feasible, _band(A[k, i], B[k, i], C[k, i], tau_max[i]))
            if not feasible:
                return MinimumTime(
                    None,
                    [],
                    None,
                    f"no duration satisfies the bounds: joint {i + 1} at s = {s[k]:.3g} "
                    "cannot stay within its bound at any speed that the others allow (gravity and friction)",
                )
    lo, u_star = feasible[-1]
    if u_star == math.inf:
        return MinimumTime(
            0.0, [], None, "the path needs no torque beyond gravity and Coulomb friction: any T > 0 works"
        )
    if u_star == 0.0:
        return MinimumTime(
            None, [], None, "no duration satisfies the bounds: only an infinitely slow motion does"
        )
    u_star, saturating = _refine_with_friction(description, path, tau_max, s, u_star)
    T_star = 1.0 / u_star
    for entry in saturating:
        entry["t"] = entry["s"] * T_star
    slowest = 1.0 / lo if lo > 0 else None
    return MinimumTime(float(T_star), saturating, slowest, None)


def _band_end(a: float, b: float, c: float, tau: float, near: float) -> float:
    """The upper end of the band (`_band`) that contains u = near or lies below it; 0 if none does."""
    ends = [hi for lo, hi in _band(a, b, c, tau) if lo <= near * (1 + 1e-9)]
    return max(ends) if ends else 0.0


def _refine_with_friction(description, path, tau_max, s, u_star) -> tuple[float, list[dict]]:
    """Sharpen u* at the binding minima of each joint's band end between grid points (as `_refine`
    does without friction); report the saturating joints."""
    A, B, C = _friction_terms(description, path, s)
    step, best, candidates = s[1] - s[0], u_star, []
    for i in range(description.n):
        column = np.array([_band_end(A[k, i], B[k, i], C[k, i], tau_max[i], u_star) for k in range(len(s))])
        padded = np.concatenate([[np.inf], column, [np.inf]])
        minima = [
            k for k in range(len(column)) if padded[k + 1] <= padded[k] and padded[k + 1] <= padded[k + 2]
        ]
        for k in [k for k in minima if column[k] <= u_star * (1 + 1e-3)][:10]:

            def end(x: float, i=i) -> float:
                a, b, c = (v[0, i] for v in _friction_terms(description, path, np.array([x])))
                return _band_end(a, b, c, tau_max[i], u_star)

            lo, hi = max(0.0, s[k] - step), min(1.0, s[k] + step)
            result = minimize_scalar(end, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
            x, value = (
                (float(result.x), float(result.fun)) if result.fun < column[k] else (float(s[k]), column[k])
            )
            candidates.append({"joint": i + 1, "s": x, "u": value})
            best = min(best, value)
    saturating = []
    for e in candidates:
        if e["u"] <= best * (1 + 1e-6):
            j = int(e["joint"]) - 1
            a, b, c = (v[0, j] for v in _friction_terms(description, path, np.array([e["s"]])))
            saturating.append({"joint": j + 1, "s": e["s"], "tau": float((a * best + b) * best + c)})
    return best, saturating
