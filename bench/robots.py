"""Figure 7: any robot. Cold derivations per preset; tau and M beside Pinocchio; a 20 s regulation.

Cold means a fresh Python process with the disk cache off, timing derive() alone (imports
excluded). Pinocchio (the `pin` wheel, installed by `make bench`) builds the same robot from the
DH table: beside one state's tau, its rnea; beside 1000 states, rnea and crba looped as a user
of it would and its batch rneaInParallel on every core, implementations' rounds interleaved; its
torques are compared with ours (max difference printed). Each row names the code the engine used
(the compiled derivation or Pinocchio: app.robots.backend). The 20 s regulation integrates its aba
in scipy's solve_ivp with the engine's method and tolerances.
"""

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from app import ROOT, robots
from app.robots import backend
from app.robots.exercises.equilibria import pd_gravity_compensation
from app.robots.newton_euler import NewtonEulerRobot
from bench.pinocchio_robot import pinocchio_model, puma_like
from bench.timing import figure, guarded, interleaved_best, interleaved_rounds

THREADS = os.cpu_count() or 1  # Pinocchio's batch on every core of the machine
SOLVER = {"rtol": 1e-8, "atol": 1e-10, "method": "LSODA"}  # as the engine's regulation

# Targets, seconds per cold derivation: a new robot's first page and lab wait on it.
TARGETS = {"planar<=3": 1.0, "planar4": 3.0, "planar5+": 5.0, "spatial": 5.0}

COLD = """
import json, sys, time
from app import robots
from app.robots.derivation import derive
spec = sys.argv[1]
d = robots.robot(json.loads(spec) if spec.startswith("{") else spec)
start = time.perf_counter()
m = derive(d)
print(json.dumps({"seconds": time.perf_counter() - start, "planar": m.planar, "n": m.n}))
"""


COLD_TAU = """
import json, time
import numpy as np
from app import robots
from app.robots import backend
from app.robots.newton_euler import NewtonEulerRobot
from bench.pinocchio_robot import puma_like
d = robots.robot(puma_like())
f = NewtonEulerRobot(d)
f.dynamics(d.values)
q = np.random.default_rng(0).uniform(-2, 2, (1000, d.n))
start = time.perf_counter()
f.tau(q, q, q, d.values)
first = time.perf_counter() - start
backend.compiled_tau(f).ready(wait=600)
print(json.dumps({"first_batch": first, "ready": time.perf_counter() - start}))
"""


def cold_compiled_tau() -> dict:
    """The PUMA-like 6R's compiled batch tau from nothing (a fresh process and an empty model cache):
    how long its first batch took (Pinocchio's, while the build starts) and when the compiled one was
    ready."""
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "XDG_CACHE_HOME": folder}
        out = subprocess.run(
            [sys.executable, "-c", COLD_TAU], cwd=ROOT, env=env, capture_output=True, text=True, check=True
        )
    result = json.loads(out.stdout)
    return figure(
        f"7. tau x {STATES} compiled for the PUMA-like 6R, cold: ready after",
        result["ready"],
        "s",
        "-",
        None,
        first_batch_ms=result["first_batch"] * 1e3,
        load_average=os.getloadavg()[0],
    )


def cold_derivation(robot: str | dict) -> dict:
    """One cold derive() of a preset (its name) or a description (its JSON) in a fresh process."""
    env = {**os.environ, "RPLAB_NO_CACHE": "1"}
    spec = robot if isinstance(robot, str) else json.dumps(robot)
    out = subprocess.run(
        [sys.executable, "-c", COLD, spec], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def _target(result: dict) -> tuple[str, float]:
    if not result["planar"]:
        return "spatial", TARGETS["spatial"]
    kind = "planar<=3" if result["n"] <= 3 else "planar4" if result["n"] == 4 else "planar5+"
    return kind, TARGETS[kind]


def planar_5r() -> dict:
    """The 4R preset with a fifth link like its others: beyond the symbolic limits while they were
    joint counts, within them as the derivation's sizes."""
    d = robots.preset("4R")
    return d | {
        "name": "Planar 5R",
        "joints": [*d["joints"], {"type": "R", "alpha": 0, "a": "l5", "d": 0, "theta": 0}],
        "links": [*d["links"], {"mass": "m5", "com": ["dc5 - l5", 0, 0], "inertia": {"zz": "I5"}}],
        "parameters": d["parameters"] | {"l5": 0.2, "dc5": 0.1, "m5": 1.0, "I5": 0.0033},
    }


STATES = 1000


def torque_rows(quick: bool) -> list[dict]:
    """tau and M of the 3R and of a spatial 6R through the engine (robots.dynamics: what the solvers and
    the lab use, whichever code that routes each quantity to), one state and a batch, beside Pinocchio's
    own calls: rnea and crba looped over the states, and its batch rneaInParallel."""
    try:
        import pinocchio as pin
    except ImportError:
        return [
            figure(
                "7. tau and M beside Pinocchio (pin missing: make bench installs it)", math.nan, "", "", None
            )
        ]
    repeat = 7 if quick else 31
    rng = np.random.default_rng(1)
    return [
        *_rows_of(pin, "3R", robots.robot("3R"), rng, repeat, one_state_target=True),
        *_rows_of(pin, "PUMA-like 6R first request", robots.robot(puma_like()), rng, repeat, False),
        *_rows_of(pin, "PUMA-like 6R derived", robots.robot(puma_like()), rng, repeat, False, derived=True),
    ]


def _rows_of(pin, label: str, d, rng, repeat: int, one_state_target: bool, derived=False) -> list[dict]:
    """One robot's rows, each labelled with the code the engine used for it (app.robots.backend);
    the one-state target (<= 3x rnea) is the 3R's. A robot too costly to derive on request gets
    Pinocchio's numbers until POST /api/robots/model derives it; `derived`: its numbers after that."""
    rows = []
    if derived:
        robots.model(d)  # as the model route does, in this process
        f = backend.routed(robots.compiled(d), NewtonEulerRobot(d))  # robots.dynamics of a stored model
    elif robots.heavy(d):  # what its first request gets, whether or not a model of it is stored by now
        f = NewtonEulerRobot(d)
    else:
        f = robots.dynamics(d)
    ours = one_state_target and not isinstance(f, NewtonEulerRobot)
    values, n = d.values, d.n
    compiled = backend.compiled_tau(f)
    if compiled is not None:  # a server builds it after its first batch; the figure times it built
        compiled.ready(wait=600)
    model = pinocchio_model(d)
    data, pool = model.createData(), pin.ModelPool(model, THREADS)
    q, dq, ddq = (rng.uniform(-2, 2, (STATES, n)) for _ in range(3))
    qT, dqT, ddqT = (np.asfortranarray(x.T) for x in (q, dq, ddq))
    out = np.zeros((n, STATES), order="F")
    M_out = np.empty((STATES, n, n))
    # other states each call: the numpy chain keeps the last states' kinematics, keyed by their bytes,
    # which a copy of the same states would reuse (copies made every figure of it a cache hit)
    batches = [(q, dq, ddq), tuple(rng.uniform(-2, 2, (STATES, n)) for _ in range(3))]
    turn = iter(range(10**9))

    def tau_batch():
        qs, dqs, ddqs = batches[next(turn) % 2]
        return f.tau(qs, dqs, ddqs, values)

    def M_batch():
        return f.M(batches[next(turn) % 2][0], values)

    def crba_looped():  # as lean as a loop gets: one array, no copies, the triangle filled by the caller
        for k in range(STATES):
            M_out[k] = pin.crba(model, data, q[k])

    times = interleaved_best(
        {
            "tau one": lambda: f.tau(q[0], dq[0], ddq[0], values),
            "rnea one": lambda: pin.rnea(model, data, q[0], dq[0], ddq[0]),
        },
        repeat=repeat,
        number=200,
    )
    rounds = interleaved_rounds(
        {
            "tau": tau_batch,
            "rnea looped": lambda: [pin.rnea(model, data, q[k], dq[k], ddq[k]) for k in range(STATES)],
            "rneaInParallel": lambda: pin.rneaInParallel(THREADS, pool, qT, dqT, ddqT, out),
            "rneaInParallel 1": lambda: pin.rneaInParallel(1, pool, qT, dqT, ddqT, out),
            "M": M_batch,
            "crba looped": crba_looped,
        },
        repeat=repeat,
    )
    times |= {name: min(r) for name, r in rounds.items()}
    # A parallel call also waits for a second core, which a busy machine makes it do in most rounds
    # and the fastest round hides: tau's batch is compared by the medians of the interleaved rounds.
    medians = {name: statistics.median(r) for name, r in rounds.items()}
    reference = np.array([pin.rnea(model, data, q[k], dq[k], ddq[k]) for k in range(STATES)])
    difference = float(np.abs(reference - f.tau(q, dq, ddq, values)).max())
    one, rnea = times["tau one"], times["rnea one"]
    engine = backend.source(f, "tau", q[0])
    rows.append(
        figure(
            f"7. tau at one state, {label} ({engine})",
            one * 1e6,
            "us",
            "<= 3x pinocchio rnea" if ours else "-",
            one <= 3 * rnea if ours else None,
            baseline="pinocchio rnea",
            baseline_value=rnea * 1e6,
            ratio=rnea / one,
        )
    )
    mine, batch, single = medians["tau"], medians["rneaInParallel"], medians["rneaInParallel 1"]
    rows.append(
        figure(
            f"7. tau x {STATES}, {label} ({backend.source(f, 'tau', q)})",
            mine * 1e3,
            "ms",
            f"<= 1x pinocchio's batch (rneaInParallel on {THREADS} threads and on 1), medians",
            mine <= min(batch, single),
            baseline=f"pinocchio rneaInParallel ({THREADS} threads), median",
            baseline_value=batch * 1e3,
            ratio=batch / mine,
            ratio_one_thread=single / mine,
            rneaInParallel_1_thread_median_ms=single * 1e3,
            rnea_looped_median_ms=medians["rnea looped"] * 1e3,
            best_round_ms=times["tau"] * 1e3,
            rneaInParallel_best_ms=times["rneaInParallel"] * 1e3,
            rneaInParallel_1_thread_best_ms=times["rneaInParallel 1"] * 1e3,
            rnea_looped_best_ms=times["rnea looped"] * 1e3,
            max_difference_Nm=difference,
            load_average=os.getloadavg()[0],
        )
    )
    mine, loop = medians["M"], medians["crba looped"]
    rows.append(
        figure(
            f"7. M x {STATES}, {label} ({backend.source(f, 'M', q)})",
            mine * 1e3,
            "ms",
            "<= 1x pinocchio crba looped (it has no batch crba), medians",
            mine <= loop,
            baseline="pinocchio crba looped, median",
            baseline_value=loop * 1e3,
            ratio=loop / mine,
            best_round_ms=times["M"] * 1e3,
            crba_looped_best_ms=times["crba looped"] * 1e3,
            max_difference=float(np.abs(_upper_mirrored(M_out) - f.M(q, values)).max()),
        )
    )
    return rows


def _upper_mirrored(M: np.ndarray) -> np.ndarray:
    """crba's M: its upper triangle, mirrored."""
    return np.triu(M) + np.swapaxes(np.triu(M, 1), -1, -2)


def simulation_rows(quick: bool) -> list[dict]:
    """The lab's PD + gravity regulation of the 3R for 20 s, beside Pinocchio's aba in scipy's solve_ivp
    (the same law, method and tolerances): CPU seconds, and how far apart the final states are."""
    try:
        import pinocchio as pin
    except ImportError:
        return [figure("7. 20 s PD + gravity beside Pinocchio (pin missing)", math.nan, "", "", None)]
    d = robots.robot("3R")
    n = d.n
    q0, q_d = np.array([0.3, 0.4, 0.5]), np.array([0.9, 1.0, 1.1])  # the lab's defaults for the 3R
    KP, KD, duration = np.full(n, 100.0), np.full(n, 20.0), 20.0
    model = pinocchio_model(d)
    data = model.createData()

    evaluations = {}

    def theirs():
        def rhs(_t, x):
            q, dq = x[:n], x[n:]
            tau = KP * (q_d - q) - KD * dq + pin.computeGeneralizedGravity(model, data, q)
            return np.concatenate([dq, pin.aba(model, data, q, dq, tau)])

        t = np.linspace(0.0, duration, 201)
        sol = solve_ivp(rhs, (0, duration), np.concatenate([q0, np.zeros(n)]), t_eval=t, **SOLVER)
        evaluations["theirs per run"] = sol.nfev
        return sol.y[:n, -1]

    def ours():
        return pd_gravity_compensation(d, q_d, KP, KD, q0, None, duration, 201).q[-1]

    cpu = {}
    for name, fn in (("ours", ours), ("theirs", theirs)):
        fn()
        rounds = []
        for _ in range(3 if quick else 9):
            start = time.process_time()
            fn()
            rounds.append(time.process_time() - start)
        cpu[name] = float(np.median(rounds))
    return [
        figure(
            "7. 20 s PD + gravity regulation, 3R (CPU)",
            cpu["ours"],
            "s",
            "<= 2x pinocchio aba + solve_ivp",
            cpu["ours"] <= 2 * cpu["theirs"],
            baseline="pinocchio aba + solve_ivp",
            baseline_value=cpu["theirs"],
            ratio=cpu["theirs"] / cpu["ours"],
            final_difference_rad=float(np.abs(ours() - theirs()).max()),
            pinocchio_evaluations=float(evaluations["theirs per run"]),
        )
    ]


def run(quick: bool = False) -> list[dict]:
    rows = []
    names = ["2R", "3R", "PRR", "4R", "3R-spatial"] if quick else list(robots.PRESETS)
    for name in names:
        rows += guarded(f"7. cold derivation, {name}", lambda name=name: [cold_row(name)])
    for spec in (planar_5r(), puma_like()):
        rows += guarded(f"7. cold derivation, {spec['name']}", lambda spec=spec: [cold_row(spec)])
    rows += guarded("7. tau and M beside Pinocchio", lambda: torque_rows(quick))
    rows += guarded("7. tau compiled, cold", lambda: [cold_compiled_tau()])
    return rows + guarded("7. 20 s PD + gravity regulation", lambda: simulation_rows(quick))


def cold_row(robot: str | dict) -> dict:
    result = cold_derivation(robot)
    kind, target = _target(result)
    return figure(
        f"7. cold derivation, {robot if isinstance(robot, str) else robot['name']}",
        result["seconds"],
        "s",
        f"<= {target:g} s ({kind})",
        result["seconds"] <= target,
    )
