"""Exercise 5: inverse dynamics on a horizontal plane, minimum time T*, tau2 where tau1 saturates."""

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, lru_cache

import numpy as np
import sympy as sp

from app.cache import disk_cached
from app.errors import NoSolutionError
from app.exercises import closed_form, rp, trajectory
from app.exercises.ex2 import TRAJ_ARGS, along_trajectory, joint_states, trajectory_states
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory
from app.model import RP
from app.model import derivation as model_derivation
from app.robots.parameters import check_number
from app.steps import Step

MAX_SAMPLES = 100_000
torque_bound = sp.Symbol("tau_max1", positive=True)  # the bound on |tau1|


@cache
@disk_cached("ex5")
def derivation() -> dict[str, Step]:
    """tau(t) along (1) with g0 = 0, the peak of |tau1|, T* and tau2 at the saturation instants."""
    tau_t = along_trajectory(model_derivation()["tau"].subs(RP.g0, 0)).applyfunc(sp.simplify)
    tau1 = tau_t[0]
    # tau1 is a multiple of cos(pi t / T): its peak is the amplitude, reached at t = 0 and t = T.
    amplitude = sp.simplify(tau1.subs(trajectory.t, 0))
    shape = sp.simplify(tau1 / amplitude)
    if sp.simplify(shape - sp.cos(sp.pi * trajectory.t / trajectory.T)) != 0:
        raise RuntimeError(f"tau1 is not amplitude * cos(pi t / T): shape {shape}")
    T_star = [r for r in sp.solve(sp.Eq(amplitude, torque_bound), trajectory.T) if r.is_positive][0]
    saturation_times = [sp.Integer(0), T_star]
    tau2_sat = [
        sp.simplify(tau_t[1].subs(trajectory.t, ts).subs(trajectory.T, T_star)) for ts in saturation_times
    ]
    return {
        "tau_t": Step("tau_t", "Inverse dynamics along (1) on a horizontal plane", r"\tau(t)", tau_t),
        "tau1_peak": Step(
            "tau1_peak", "Peak of |tau1|, at t = 0 and t = T", r"\max_t |\tau_{1}(t)|", amplitude
        ),
        "T_star": Step("T_star", "Minimum motion time", r"T^{*}", T_star),
        "tau2_at_0": Step(
            "tau2_at_0", "Force at joint 2 when tau1 saturates at t = 0", r"\tau_{2}(0)", tau2_sat[0]
        ),
        "tau2_at_T": Step(
            "tau2_at_T", "Force at joint 2 when tau1 saturates at t = T*", r"\tau_{2}(T^{*})", tau2_sat[1]
        ),
    }


@cache
def _compiled():
    d = derivation()
    args = (trajectory.t, *TRAJ_ARGS, *RP.parameters)
    sat_args = (trajectory.a, trajectory.b, trajectory.k, torque_bound, *RP.parameters)
    return (
        closed_form.compile_vector(args, d["tau_t"].expr),
        sp.lambdify((*TRAJ_ARGS, *RP.parameters), d["tau1_peak"].expr, modules="math"),
        sp.lambdify(sat_args, d["T_star"].expr, modules="math"),
    )


@cache
def _horizontal_along() -> Callable:
    """The engine's tau with g0 = 0 along (1): one compiled function of (t, a, b, k, T, *Robot.values())
    giving (tau1, tau2), each a contiguous array of t's shape."""
    return rp.along(
        lambda m: m.tau,
        trajectory_states(),
        (trajectory.t, *TRAJ_ARGS),
        zero=("g0",),
        compiler=closed_form.compile_columns,
    )


def warm() -> None:
    """Derive Ex. 5 and compile its answers, once per process."""
    _compiled()
    _horizontal_along()
    rp.warm()


def torque_along(robot: Robot, traj: Trajectory, t) -> np.ndarray:
    """Ex. 5: tau(t) along (1) with g0 = 0, shape (N, 2), from the derivation's closed form."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    return _compiled()[0](t, *traj.values(), *robot.values())


def horizontal_torque(robot: Robot, traj: Trajectory, t) -> np.ndarray:
    """tau = M ddq + c + g with g0 = 0 at the times t of (1), shape (N, 2), by the engine's model."""
    q, dq, ddq = joint_states(traj, t)
    return rp.engine().tau(q, dq, ddq, {**rp.values(robot), "g0": 0.0})


def inverse_dynamics(robot: Robot, traj: Trajectory, samples: int = 201) -> tuple[np.ndarray, np.ndarray]:
    """Ex. 5: times t in [0, T] and tau(t), shapes (samples,) and (samples, 2)."""
    t, tau1, tau2 = torque_columns(robot, traj, samples)
    return t, np.column_stack((tau1, tau2))


def torque_columns(robot: Robot, traj: Trajectory, samples: int = 201) -> tuple[np.ndarray, ...]:
    """Ex. 5's inverse dynamics as columns: t in [0, T], tau1(t), tau2(t), each (samples,), contiguous."""
    if isinstance(samples, bool) or not isinstance(samples, int) or not 2 <= samples <= MAX_SAMPLES:
        raise NoSolutionError(f"samples must be an integer in 2..{MAX_SAMPLES}; got {samples!r}.")
    t = sample_times(traj.T, samples)
    # numpy scalars, as in joint_states: a huge T makes T**2 inf rather than raise OverflowError
    with np.errstate(over="ignore"):
        tau1, tau2 = _horizontal_along()(t, *map(np.float64, traj.values()), *map(np.float64, robot.values()))
    return t, tau1, tau2


def sample_times(T: float, samples: int) -> np.ndarray:
    """np.linspace(0, T, samples), bit for bit (its own steps for a float stop), for samples >= 2."""
    # linspace's generality (array bounds, dtypes, axes) cost a tenth of a new question's answer
    step = T / (samples - 1)
    if step == 0.0:  # a subnormal T: linspace divides first, then multiplies
        return np.linspace(0.0, T, samples)
    t = _indices(samples) * step
    t[-1] = T
    return t


@lru_cache(maxsize=8)
def _indices(samples: int) -> np.ndarray:
    """0.0, 1.0, ..., samples - 1 (read-only): each new T multiplies them, instead of filling them anew."""
    indices = np.arange(samples, dtype=float)
    indices.flags.writeable = False
    return indices


def tau1_peak(robot: Robot, traj: Trajectory) -> float:
    """max |tau1(t)| over [0, T] (N m)."""
    return float(_compiled()[1](*traj.values(), *robot.values()))


@dataclass(frozen=True)
class MinTime:
    """T* (s), the instants where |tau1| = tau_max1 (s), and tau2 there (N)."""

    T_star: float
    saturation_times: list[float]
    tau2_at_saturation: list[float]


def min_motion_time(robot: Robot, a: float, b: float, k: float, tau_max1: float) -> MinTime:
    """Ex. 5: T* = pi sqrt((a1 + m2 k^2) b / tau_max1) (the derivation's), and tau2 at t = 0 and t = T*
    (the engine's model on the trajectory of duration T*: tau1 peaks at the ends, so |tau1| = tau_max1 there)."""
    a = check_number("a", a, -np.inf)
    b, k, tau_max1 = check_number("b", b), check_number("k", k), check_number("tau_max1", tau_max1)
    T_star = _compiled()[2](a, b, k, tau_max1, *robot.values())
    if not np.isfinite(T_star) or T_star <= 0:
        raise NoSolutionError("No positive minimum time exists for these values.")
    times = [0.0, float(T_star)]
    tau = horizontal_torque(robot, Trajectory(a, b, k, float(T_star)), times)
    return MinTime(float(T_star), times, [float(tau[0, 1]), float(tau[1, 1])])
