"""Closed loops on any described robot: the course's control, interaction and collision families.

- plant.py: the robot as a controller sees it at chosen parameter values (M, c, g, friction, the
  Christoffel C(q, dq) v and C(q, dq)^T dq, the regressor where the robot is derived);
- integrate.py: the one integrator of every closed loop (scipy's LSODA, bounded like the other
  robot solves: an evaluation cap and the admitted job's time limit);
- loop.py: a rigid robot, a control law and the torques the world applies, simulated;
- laws.py: the control laws (regulation and trajectory tracking) as pure functions of the state;
- gravity_bound.py: alpha, the bound on ||dg/dq|| the regulation conditions compare gains with;
- regulation.py: PD with constant or iteratively learned gravity compensation, equilibria and V;
- elastic.py: elastic joints under motor-side PD with gravity compensation at the set point;
- transmission.py: two masses coupled by a damped spring (model, regulation, inverse dynamics);
- dynamic_redundancy.py: a redundant robot driven by the torque-norm-minimizing schemes.
"""
