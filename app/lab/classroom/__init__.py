"""Classroom mode: a presenter drives a shared session, a room of students follows it or explores.

Three Viser servers join the lab's (all on 127.0.0.1, reached only through app.lab.classroom.routes):

* ``present``: the presenter's own lab (a normal per-tab Session, behind the secret);
* ``room``: the shared session, drawn once on server-wide scene nodes and display elements
  (``app.lab.classroom.mirror``) and fed to every follower by one hub (``app.lab.classroom.hub``);
* ``explore``: a student's own lab, each new tab seeded with the shared session's current values.

A sync thread publishes the presenter's state on the classroom's bus at 30 Hz (the exercise, every
control and the player's clock) and copies what the bus says drives into the shared session. The
bus is this process (one worker) or Redis (many workers, many machines: ``app.lab.classroom.bus``), so
the presenter's tab may be in any worker and its followers in every one. With no presenter heard,
the shared session plays on by itself, and the next presenter's tab starts from where it stands.

The classroom wraps the lab: it adds its servers to a running ``Lab`` and reads its sessions; the
lab knows nothing of it. It is a feature of the lab (a room of lab sessions, through the lab's
session, relay and wire), so it lives inside the lab's package, one adapter with it.
"""
