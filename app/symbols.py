"""The exam's symbols, named exactly as the answer checker's ASCII syntax spells them."""

import sympy as sp

# Joint positions, velocities and accelerations (real: they enter sin/cos).
q1, q2 = sp.symbols("q1 q2", real=True)
dq1, dq2 = sp.symbols("dq1 dq2", real=True)
ddq1, ddq2 = sp.symbols("ddq1 ddq2", real=True)

q = sp.Matrix([q1, q2])
dq = sp.Matrix([dq1, dq2])
ddq = sp.Matrix([ddq1, ddq2])

# Robot parameters: lengths, masses and inertias are positive (dc1, I1, I2, l2 may be zero
# numerically, but declaring them positive lets sympy simplify square roots soundly).
l1, l2, dc1 = sp.symbols("l1 l2 dc1", positive=True)
m1, m2 = sp.symbols("m1 m2", positive=True)
I1, I2 = sp.symbols("I1 I2", positive=True)
g0 = sp.symbols("g0", nonnegative=True)

ROBOT_SYMBOLS = (l1, l2, dc1, m1, m2, I1, I2, g0)

# Exercise 2 and 5: trajectory (1) and time.
a, b, k, T = sp.symbols("a b k T", positive=True)
t = sp.symbols("t", nonnegative=True)

# Exercise 3: the momentum constraint value.
c = sp.symbols("c", positive=True)

# Exercise 4: target impedance, desired force, contact point.
Md, Dd, Kd, KD, KP, Fd = sp.symbols("Md Dd Kd KD KP Fd", positive=True)
xE, yE = sp.symbols("xE yE", real=True)
x, y, dx, dy = sp.symbols("x y dx dy", real=True)
Fx, Fy = sp.symbols("Fx Fy", real=True)
ax, ay = sp.symbols("ax ay", real=True)
Ke, De = sp.symbols("Ke De", nonnegative=True)

# Exercise 5: the torque bound.
tau_max1 = sp.symbols("tau_max1", positive=True)

# Dynamic coefficients of the linear parametrization (Exercise 1b).
a1, a2, a3 = sp.symbols("a1 a2 a3", real=True)

# Every symbol a student may use, by its ASCII name (the checker's whitelist draws on this).
BY_NAME: dict[str, sp.Symbol] = {
    s.name: s
    for s in (
        q1,
        q2,
        dq1,
        dq2,
        ddq1,
        ddq2,
        *ROBOT_SYMBOLS,
        a,
        b,
        k,
        T,
        t,
        c,
        Md,
        Dd,
        Kd,
        KD,
        KP,
        Fd,
        xE,
        yE,
        tau_max1,
    )
}
