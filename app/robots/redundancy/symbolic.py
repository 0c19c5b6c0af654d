"""The task Jacobian J(q) and J-dot(q, dq) of a derivable robot, symbolically, as derivation steps.

From the derivation's forward kinematics (the frames T_0^i and the tool point, in the robot's
parameter names): J = d r / d q for positions and points, the frames' z axes for angular rows,
and J-dot = sum_i dJ/dq_i dq_i.
"""

import sympy as sp

from app.robots.derivation import IN_PLANE, RobotModel
from app.robots.redundancy.tasks import AXES, Task
from app.steps import Step


def _exact(x: float) -> sp.Expr:
    return sp.nsimplify(x, rational=True)


def _linear_rows(model: RobotModel, frame: int, offset, rows: list[int]) -> sp.Matrix:
    T = model.frames[frame]
    p = T[:3, :3] * sp.Matrix([_exact(v) for v in offset]) + T[:3, 3]
    return sp.Matrix([p[r] for r in rows]).jacobian(sp.Matrix(model.q))


def _angular_rows(model: RobotModel, frame: int, rows: list[int]) -> sp.Matrix:
    columns = []
    for j in range(model.n):
        revolute = model.joint_types[j] == "R"
        z = model.frames[j][:3, 2] if (revolute and j < frame) else sp.zeros(3, 1)
        columns.append([z[r] for r in rows])
    return sp.Matrix(columns).T


def task_jacobian(model: RobotModel, task: Task) -> tuple[sp.Matrix, str]:
    """J of one task (pointing: its two parts J_p and J_alpha stacked) and what its rows are."""
    n = model.n
    if task.kind == "joint":
        return sp.Matrix([[1 if j == task.joint - 1 else 0 for j in range(n)]]), f"q_{task.joint}"
    if task.kind == "position":
        rows = [AXES[k] for k in task.components]
        p = sp.Matrix([model.tool[r] for r in rows])
        return p.jacobian(sp.Matrix(model.q)), ", ".join(task.components)
    if task.kind == "point":
        rows = [AXES[k] for k in task.components]
        return _linear_rows(model, task.link, task.offset, rows), ", ".join(task.components)
    if task.spatial:  # its two parts: the tool point's J_v and the last frame's J_w, stacked
        J_v = sp.Matrix(list(model.tool[:3])).jacobian(sp.Matrix(model.q))
        return J_v.col_join(_angular_rows(model, model.n, [0, 1, 2])), "p, w (the tool point, the last frame)"
    normal = model.plane_normal
    if task.kind == "orientation":
        rows = [normal] if task.components == ("phi",) else [AXES[k] for k in task.components]
        return _angular_rows(model, model.n, rows), ", ".join(task.components)
    u, v = IN_PLANE[normal]
    J_p = sp.Matrix([model.tool[u], model.tool[v]]).jacobian(sp.Matrix(model.q))
    return J_p.col_join(_angular_rows(model, model.n, [normal])), "p (in the plane), alpha"


def steps(model: RobotModel, tasks: list[Task]) -> list[Step]:
    """Each task's J(q) and J-dot(q, dq), then the stacked ones."""
    out, stacked = [], []
    for i, task in enumerate(tasks, start=1):
        J, rows = task_jacobian(model, task)
        J = J.applyfunc(sp.simplify)
        title = f"Task {i} ({task.kind}: {rows}): its Jacobian"
        if task.spatial:
            title += (
                " [J_v; J_w]; J_r = (b_k x u)^T J_w - b_k^T (I - u u^T) J_v / |p_t - p| for the last frame's "
                f"two axes b_k other than {task.axis}, u the unit direction from the tool point to the target"
            )
        elif task.kind == "pointing":
            title += " [J_p; J_alpha]; J_r = J_alpha_d J_p - J_alpha with J_alpha_d = (p_ty - p_y, -(p_tx - p_x)) / |p_t - p|^2"
        out.append(Step(f"J{i}", title, rf"J_{{{i}}}(q)", J))
        if task.spatial:
            others = [AXES[b] for b in AXES if b != task.axis]
            B = model.frames[model.n][:3, :3].extract([0, 1, 2], others).applyfunc(sp.simplify)
            out.append(
                Step(f"B{i}", f"Task {i}: the last frame's axes b_1, b_2 (in frame 0)", rf"B_{{{i}}}(q)", B)
            )
        dJ = sum((J.diff(qj) * dqj for qj, dqj in zip(model.q, model.dq, strict=True)), sp.zeros(*J.shape))
        out.append(
            Step(
                f"dJ{i}",
                f"Task {i}: the time derivative of its Jacobian",
                rf"\dot{{J}}_{{{i}}}(q, \dot{{q}})",
                dJ.applyfunc(sp.simplify),
            )
        )
        if task.kind != "pointing":
            stacked.append(J)
    if len(stacked) > 1:
        J = sp.Matrix.vstack(*stacked)
        out.append(Step("J", "The stacked task Jacobian", "J(q)", J))
    return out
