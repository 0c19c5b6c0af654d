"""Which code computes each numeric quantity of a robot: the compiled derivation, Pinocchio
(app.robots.pinocchio_chain), our composite rigid bodies printed for the robot (app.robots.crba) or
our Newton-Euler printed for it and compiled by numba (app.robots.compiled_rnea), chosen by
measurement; our vectorized numpy Newton-Euler and composite rigid bodies
(app.robots.newton_euler) were measured too, and lost.

Measured on this 2-core machine on 2026-12-20 (fastest of interleaved rounds unless said), the
PUMA-like 6R:

- tau of 1000 states: Pinocchio's rneaInParallel 0.41 ms on 2 threads, 0.81 ms on 1, rnea looped
  in Python 1.5 ms, our numpy Newton-Euler 2.5 ms, the compiled closed forms (derivable with the
  limits lifted) 3.7 ms; at 10 states 5 us, 10 us, 16 us, 330 us and 1.5 ms. But a parallel call
  waits for its slowest thread: with other sessions' work on both cores (load average 5), over
  20 s of calls back to back the medians were 10.6 ms on 2 threads, 0.94 ms on 1, 2.0 ms looped.
  Newton-Euler printed for the robot as straight-line scalar code with its 0s and ±1s folded (505
  operations a state for this 6R) and compiled by numba into one loop over the states
  (app.robots.compiled_rnea), measured 2026-12-22 at load average 5.5-6.5 beside those calls in the
  same process: 0.09 ms on 1 thread and 0.045 ms on 2 (fastest of 200 calls; medians 0.09-0.10 and
  0.05 ms) against rneaInParallel's 0.71 and 0.36 ms (medians 0.72-0.73 and 0.47-16 ms): 8x on
  either. So a batch's tau is that compiled loop once it is built, on every core while the load
  leaves them free and on one thread otherwise (pinocchio_chain.threads_to_use), and
  rneaInParallel's before (a build takes 5-7 s at that load, 10-12 s at load 20, in a subprocess
  and a thread: no request waits for the compile; loading it, numba's start, once per process,
  holds the GIL for up to 0.3 s at a time at load 13) and for c and g, which keep Pinocchio's
  batch.
- tau at one state: rnea 1.2 us, the compiled tau 32 us and c 25 us (the closed forms of c grow
  like n^3, rnea like n). So tau, c and the PD + gravity loop (aba) of a robot of PINOCCHIO_JOINTS
  joints or more are Pinocchio's, derivable or not. Below, the compiled ones: the 3R's one-state
  tau 4 us, its 1000 states 0.29-0.46 ms against rneaInParallel's 0.23-0.28 ms on a quiet
  machine, not worth Pinocchio's import (0.3-0.6 s) on a robot the course derives.
- M of 1000 states: the compiled M (derivable with the limits lifted) 0.75 ms, Pinocchio's crba
  looped 1.37 ms (it has no batch crba; its WORLD convention no faster), our numpy composite rigid
  bodies 2.6 ms (its kinematics alone 2.7 ms: arrays of every link and state outgrow the caches);
  at 300 states 0.37 ms, 0.40 ms; at 100 0.29 ms, 0.13 ms and 0.30 ms; at 10 0.26 ms, 0.014 ms.
  Composite rigid bodies printed as straight-line numpy with the robot's 0s and ±1s folded in
  (app.robots.crba; 748 operations on rows of states for this 6R), measured 2026-12-21 under a
  load average of 8-10 with crba looped interleaved: 0.90-1.06 ms per 1000 states against crba's
  1.56-1.70 ms (fastest rounds; medians 1.15-1.33 ms against 1.9-8.3 ms), 0.68 ms against 0.43 ms
  at 300 states, 0.5-0.6 ms against 0.15 ms at 100 (the program's calls cost the same whatever
  the states; a robot with fewer 0s and ±1s has more: 1065 and 1376 operations for random 6-joint
  robots, tying crba at 1000 states). So M is crba's, looped, below CRBA_LOOP_BELOW states, and
  from there the compiled M where the robot is derived (as fast as the printed program within the
  load's noise), else the printed program's from a batch of as many states as it has operations
  (crba.worth_printing), crba's below.
- g: the compiled g (1.8 us at one state, 0.31 ms at 1000) as fast as Pinocchio's, so it stays.

Pinocchio 4.1's batch calls are rneaInParallel and abaInParallel (and collisions'): a batch's g is
rneaInParallel at zero velocity and acceleration, c on a copy of the model without gravity.

Every route has the interface of the compiled model (M, c, g, tau of states (n,), (N, n) or
(..., n) and the parameter values) and agrees with it to 1e-9 (tests/robots/test_robots_backend.py).
"""

import os

import numpy as np

from app.robots.compiled_rnea import BatchTau
from app.robots.crba import BATCH_FROM
from app.robots.newton_euler import NewtonEulerRobot
from app.robots.numeric import CompiledRobot
from app.robots.pinocchio_chain import threads_to_use

PINOCCHIO_JOINTS = 5  # from this many joints, tau, c and the loop by Pinocchio
# states: a smaller batch's M by crba looped; a larger one's compiled if the robot is derived, else by
# composite rigid bodies printed for it (app.robots.crba) if the batch is large enough for its program
CRBA_LOOP_BELOW = BATCH_FROM


def states(q) -> int:
    """The number of states in q (..., n); 0 for one state of shape (n,)."""
    shape = np.shape(q)
    return 0 if len(shape) <= 1 else int(np.prod(shape[:-1]))


def M_by_crba(q) -> bool:
    """Whether Pinocchio's crba (one state, or looped over a small batch) is a derived robot's faster M
    of q than its compiled M."""
    return states(q) < CRBA_LOOP_BELOW


class Routed:
    """A derived robot of PINOCCHIO_JOINTS joints or more: the compiled model, with tau, c, the loop
    and small batches' M by Pinocchio at the same parameter values."""

    def __init__(self, compiled: CompiledRobot, numeric: NewtonEulerRobot):
        self.compiled, self.numeric = compiled, numeric

    def __getattr__(self, name: str):
        return getattr(self.compiled, name)

    def tau(self, q, dq, ddq, values: dict[str, float]) -> np.ndarray:
        return self.numeric.tau(q, dq, ddq, values)

    def c(self, q, dq, values: dict[str, float]) -> np.ndarray:
        return self.numeric.c(q, dq, values)

    def M(self, q, values: dict[str, float]) -> np.ndarray:
        if M_by_crba(q):
            return self.numeric.dynamics(values).M(q)
        return self.compiled.M(q, values)

    def closed_loop(self, x: list[float], values: dict[str, float], kp, kd, qd) -> list[float]:
        """[dq, ddq] of the PD + gravity loop by Pinocchio's aba, at the values the compiled model's
        loop takes (its parameter_values), so every caller of that loop can call this one."""
        return self.numeric.closed_loop(x, values, kp, kd, qd)


def routed(compiled: CompiledRobot, numeric: NewtonEulerRobot) -> "CompiledRobot | Routed":
    """The numeric model of a derived robot: the compiled one, routed to Pinocchio where it is faster."""
    return compiled if compiled.n < PINOCCHIO_JOINTS else Routed(compiled, numeric)


def compiled_tau(f, values: dict[str, float] | None = None) -> BatchTau | None:
    """The compiled batch tau (app.robots.compiled_rnea) of a numeric model whose batch tau is not the
    compiled derivation's, at the values (its robot's own if None); None for the others."""
    numeric = f if isinstance(f, NewtonEulerRobot) else f.numeric if isinstance(f, Routed) else None
    if numeric is None:
        return None
    return numeric.dynamics(numeric.description.values if values is None else values).batch_tau


def source(f, quantity: str, q, values: dict[str, float] | None = None) -> str:
    """Which code computes `quantity` (tau, c, g, M) of the states q for the numeric model f at the
    values (its robot's own if None), in words."""
    beyond = isinstance(f, NewtonEulerRobot)
    pinocchio = beyond or isinstance(f, Routed)
    if quantity in ("tau", "c") and pinocchio or quantity == "g" and beyond:
        if states(q) == 0:
            return "Pinocchio rnea"
        threads = threads_to_use(os.cpu_count() or 1)
        on = f"{threads} thread{'s' if threads > 1 else ''}"
        compiled = compiled_tau(f, values) if quantity == "tau" else None
        if compiled is not None and compiled.built:
            return f"rplab Newton-Euler printed for the robot, numba, {on}"
        return f"Pinocchio rneaInParallel, {on}"
    if quantity == "M" and beyond and f.printed_M(q, f.description.values if values is None else values):
        return "rplab composite rigid bodies, printed numpy"
    if quantity == "M" and (beyond or isinstance(f, Routed) and M_by_crba(q)):
        return "Pinocchio crba" if states(q) == 0 else "Pinocchio crba looped"
    return "compiled"
