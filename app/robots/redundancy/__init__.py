"""Kinematic and dynamic redundancy on any robot description: tasks, their Jacobians and the schemes.

- kinematics.py: the geometric Jacobian of any point of the chain and its time derivative, from frames;
- tasks.py: the task types (position, orientation, point on a link, pointing planar or spatial, single
  joint), stacked;
- inverses.py: pseudoinverse, weighted and damped inverses, the null-space projector;
- objectives.py: H(q) to optimize in the null space (manipulability, joint range, obstacle distance);
- priority.py: task augmentation, task priority (recursive) and reverse priority;
- sns.py: saturation in the null space with joint bounds and the task scaling factor (greedy, optimal);
- reduced_gradient.py: the reduced gradient method;
- dynamic.py: acceleration-level resolution and the torque-norm-minimizing solutions;
- solve.py / simulate.py: one instant and a task trajectory, for the adapters (the torque schemes
  closed on the robot's dynamics: app.robots.control.dynamic_redundancy);
- symbolic.py: the task Jacobian as derivation steps where the robot is derivable.
"""
