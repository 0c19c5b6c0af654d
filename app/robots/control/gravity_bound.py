"""The bound alpha on the gravity term's gradient: ||dg/dq (q)|| <= alpha for every q (2-norm).

alpha is what the regulation laws' gain conditions compare the gains with (lambda_min(Kp) > alpha).

* A derived robot: dg/dq is sympy's derivative of the model's g, at the given values read exactly;
  each entry is a polynomial in the used revolute joints' sines and cosines and the sliding joints'
  d. Branch and bound over the joint space: on each box, rigorous interval enclosures of the entries
  (app.robots.intervals) bound ||dg/dq|| by || |G|_max ||_2 (the 2-norm is monotone on entrywise
  magnitudes) and by ||G(mid)||_2 + || radius ||_2 (the enclosure about the midpoint); boxes whose
  bound exceeds the best value found at a midpoint by more than TOLERANCE are split. The largest
  bound of every box is alpha: proven, up to the floating-point norm of a midpoint (widened by
  NORM_MARGIN relative).
* Otherwise (a robot Newton-Euler computes, or entries that are no such polynomial): dg/dq by
  central differences of g, its norm maximized from a grid and local searches: "sampled", a lower
  estimate of the true bound.

Revolute joints cover the whole turn (g is periodic in them). A sliding joint's d is unbounded, and
g is affine in it where it enters at all: where dg/dq depends on d no finite alpha exists over every
d, so a range [lo, hi] must be given for it (or the request is refused naming `ranges`).
"""

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy.optimize import minimize

from app import robots
from app.robots import intervals
from app.robots.control.plant import Plant, plant
from app.robots.definiteness import in_sines_and_cosines
from app.robots.description import Description, _exact
from app.robots.field_error import FieldError
from app.workers import checkpoint

TOLERANCE = 1e-3  # a box is split while its bound exceeds the best found value by this, relative
NORM_MARGIN = 1e-9  # the midpoint's floating-point 2-norm, widened (its rounding error is ~1e-15)
MAX_BOXES = 30_000  # a few seconds at most: past it the bound so far is returned, its gap stated
MAX_TERM_BOXES = 5_000_000  # and boxes times the entries' terms (a 4R's entries have ~100 terms each)
MAX_PROVEN_JOINTS = 4  # boxes multiply by 2^k per halving in k joints: beyond, dg/dq is sampled
GRID = 4096  # configurations sampled when the bound cannot be proven
FD_STEP = 1e-6
TURN = (-math.pi, math.pi)


@dataclass(frozen=True)
class GravityBound:
    """alpha [N m/rad, N/m or mixed] with how it was found: proven (an upper bound) or sampled."""

    alpha: float
    found: float  # the largest ||dg/dq|| at a configuration found (<= the true maximum)
    at: tuple[float, ...]  # that configuration
    proven: bool
    method: str


def gravity_bound(d: Description, ranges: list[tuple[float, float] | None] | None = None) -> GravityBound:
    """alpha = max over the joint space of ||dg/dq (q)||_2, proven where the model is derived."""
    box = _box(d, ranges)
    if robots.derivable(d):
        G, q = _symbolic_gradient(d)
        used = sorted({i for i, s in enumerate(q) for e in G if s in e.free_symbols})
        for i in used:
            if box[i] is None:
                raise FieldError(
                    "ranges",
                    f"dg/dq depends on the sliding joint q{i + 1}, unbounded over every d: give its range "
                    "[lo, hi] in m",
                )
        if len(used) <= MAX_PROVEN_JOINTS:
            proven = _branch_and_bound(d, G, q, used, box)
            if proven is not None:
                return proven
    return _sampled(d, box)


def _box(d: Description, ranges) -> list[tuple[float, float] | None]:
    """Each joint's range: given, else the whole turn (revolute) or None (sliding: unbounded)."""
    if ranges is not None and len(ranges) != d.n:
        raise FieldError("ranges", f"must have {d.n} entries (null for a joint's default range)")
    out: list[tuple[float, float] | None] = []
    for i, kind in enumerate(d.joint_types):
        given = None if ranges is None else ranges[i]
        if given is not None:
            lo, hi = float(given[0]), float(given[1])
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise FieldError(f"ranges[{i}]", "must be [lo, hi] with lo < hi, finite")
            out.append((lo, hi))
        else:
            out.append(TURN if kind == "R" else None)
    return out


def _symbolic_gradient(d: Description) -> tuple[sp.Matrix, tuple[sp.Symbol, ...]]:
    """dg/dq of the derived model, at the description's values read exactly."""
    m = robots.model(d)
    subs = {d.symbols[k]: _exact(v) for k, v in d.values.items() if k in d.symbols}
    g = sp.Matrix(m.g).xreplace(subs)
    return g.jacobian(sp.Matrix(m.q)), m.q


def _branch_and_bound(d, G: sp.Matrix, q, used: list[int], box) -> GravityBound | None:
    """The proven bound by interval enclosures of dg/dq's entries on boxes; None if not polynomial."""
    n = d.n
    entry = [sp.lambdify([q], e, "numpy") for e in G]

    def values_at(points: np.ndarray) -> np.ndarray:
        """dg/dq at each of the points (N, n), vectorized entry by entry (N, n, n)."""
        columns = tuple(points.T)
        return np.stack(
            [np.broadcast_to(np.asarray(f(columns), dtype=float), len(points)) for f in entry], -1
        ).reshape(-1, n, n)

    def value(point: np.ndarray) -> np.ndarray:
        return values_at(point[None, :])[0]

    if not used:  # dg/dq is constant
        a = float(np.linalg.norm(value(np.zeros(n)), 2))
        return GravityBound(a * (1 + NORM_MARGIN), a, (0.0,) * n, True, "exact (dg/dq does not depend on q)")
    kinds = [d.joint_types[i] for i in used]
    written = in_sines_and_cosines(d, G, q, used)
    if written is None:
        return None
    gens, entries = written
    try:
        enclosures = [intervals.Enclosure(sp.Poly(e, *gens, domain="QQ")) for e in entries]
    except (sp.PolynomialError, sp.polys.polyerrors.CoercionFailed):
        return None

    lo = np.array([[box[i][0] for i in used]], dtype=float)
    hi = np.array([[box[i][1] for i in used]], dtype=float)
    rest = np.zeros(n)  # the joints dg/dq does not depend on: any value

    def at(points: np.ndarray) -> np.ndarray:
        full = np.tile(rest, (len(points), 1))
        full[:, used] = points
        return full

    terms = sum(len(e.exponents) for e in enclosures)
    best, best_at = -1.0, np.zeros(n)
    settled = 0.0  # the largest bound of the boxes no longer split
    boxes = 0
    while len(lo):
        checkpoint()
        boxes += len(lo)
        variables = _variables(lo, hi, kinds)
        bounds = [e(variables) for e in enclosures]
        low = np.stack([b[0] for b in bounds], -1).reshape(-1, n, n)
        high = np.stack([b[1] for b in bounds], -1).reshape(-1, n, n)
        mids = at((lo + hi) / 2)
        values = values_at(mids)
        norms = np.linalg.norm(values, 2, axis=(1, 2))
        k = int(np.argmax(norms))
        if norms[k] > best:
            best, best_at = _climbed(value, mids[k], used, box)
        magnitude = np.maximum(np.abs(low), np.abs(high))
        radius = np.maximum(np.abs(low - values), np.abs(high - values))
        upper = np.minimum(
            np.linalg.norm(magnitude, 2, axis=(1, 2)) * (1 + NORM_MARGIN),
            norms * (1 + NORM_MARGIN) + np.linalg.norm(radius, 2, axis=(1, 2)) * (1 + NORM_MARGIN),
        )
        split = upper > best * (1 + TOLERANCE)
        if (~split).any():
            settled = max(settled, float(upper[~split].max()))
        lo, hi = lo[split], hi[split]
        if boxes + 2 * len(lo) > MAX_BOXES or (boxes + 2 * len(lo)) * terms > MAX_TERM_BOXES:
            if len(lo):
                settled = max(settled, float(upper[split].max()))
                return GravityBound(
                    settled,
                    best,
                    tuple(best_at),
                    True,
                    f"proven upper bound (interval arithmetic on {boxes} boxes; the budget ended the "
                    f"refinement {100 * (settled / best - 1):.2g}% above the largest value found)",
                )
            break
        widest = np.argmax(hi - lo, axis=1)
        rows = np.arange(len(lo))
        middle = (lo[rows, widest] + hi[rows, widest]) / 2
        lo2, hi2 = lo.copy(), hi.copy()
        hi[rows, widest] = middle
        lo2[rows, widest] = middle
        lo, hi = np.concatenate([lo, lo2]), np.concatenate([hi, hi2])
    return GravityBound(
        max(settled, best),
        best,
        tuple(best_at),
        True,
        f"proven upper bound (sympy's dg/dq bounded by interval arithmetic on {boxes} boxes covering the "
        f"joint space; within {100 * TOLERANCE:g}% of the largest value found)",
    )


def _climbed(value, start: np.ndarray, used: list[int], box) -> tuple[float, np.ndarray]:
    """A local maximum of ||dg/dq|| from a box's midpoint (within the ranges): a larger lower bound
    lets the branch and bound drop more boxes."""
    x0 = start[used]

    def negative(x):
        point = start.copy()
        point[used] = x
        return -float(np.linalg.norm(value(point), 2))

    bounds = [box[i] for i in used]
    result = minimize(negative, x0, bounds=bounds, method="L-BFGS-B")
    point = start.copy()
    point[used] = result.x
    found, at_start = -float(result.fun), -negative(x0)
    return (found, point) if found > at_start else (at_start, start)


def _variables(lo: np.ndarray, hi: np.ndarray, kinds: list[str]) -> list[intervals.Interval]:
    out: list[intervals.Interval] = []
    for j, kind in enumerate(kinds):
        if kind == "R":
            out += [intervals.sin(lo[:, j], hi[:, j]), intervals.cos(lo[:, j], hi[:, j])]
        else:
            out.append((lo[:, j], hi[:, j]))
    return out


def gradient(p: Plant, q: np.ndarray) -> np.ndarray:
    """dg/dq at q by central differences of g (error ~1e-9 relative)."""
    q = np.asarray(q, dtype=float)
    columns = []
    for j in range(p.n):
        h = FD_STEP * (1.0 + abs(q[j]))
        e = np.zeros(p.n)
        e[j] = h
        columns.append((p.g(q + e) - p.g(q - e)) / (2 * h))
    return np.column_stack(columns)


def _sampled(d: Description, box) -> GravityBound:
    """The largest ||dg/dq|| over a random sample of the box and local maximizations from the best."""
    p = plant(d)
    n = d.n
    if any(b is None for b in box):
        # without the symbolic model, whether dg/dq depends on d is probed: a change along d
        for i, b in enumerate(box):
            if b is None and _depends_on(p, i):
                raise FieldError(
                    "ranges",
                    f"dg/dq depends on the sliding joint q{i + 1}, unbounded over every d: give its range "
                    "[lo, hi] in m",
                )
        box = [b if b is not None else (0.0, 0.0) for b in box]
    lo = np.array([b[0] for b in box])
    hi = np.array([b[1] for b in box])
    rng = np.random.default_rng(0)
    points = lo + (hi - lo) * rng.random((GRID, n))
    norms = []
    for x in points:
        checkpoint()
        norms.append(float(np.linalg.norm(gradient(p, x), 2)))
    order = np.argsort(norms)[::-1][:8]
    best, best_at = norms[order[0]], points[order[0]]
    bounds = list(zip(lo, hi, strict=True))
    for k in order:
        result = minimize(
            lambda x: -float(np.linalg.norm(gradient(p, x), 2)), points[k], bounds=bounds, method="L-BFGS-B"
        )
        if -result.fun > best:
            best, best_at = float(-result.fun), result.x
    return GravityBound(
        best,
        best,
        tuple(float(v) for v in best_at),
        False,
        f"sampled ({GRID} configurations and local maximizations of finite-difference dg/dq), not proven",
    )


def _depends_on(p: Plant, i: int) -> bool:
    rng = np.random.default_rng(2)
    for q in rng.uniform(-1.0, 1.0, (6, p.n)):
        shifted = q.copy()
        shifted[i] += 1.7
        if not np.allclose(gradient(p, q), gradient(p, shifted), rtol=1e-6, atol=1e-8):
            return True
    return False
