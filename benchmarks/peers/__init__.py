"""Benchmark fixtures: a flexarm robot description as a MuJoCo and as an Exudyn model.

These are **benchmark fixtures, not part of the library**: they exist so that
``benchmarks/bench_peers.py`` can hold flexarm's locked-joint frequencies and its speed
against two independent multibody engines on the same arm, and so that
``tests/test_peers.py`` can check that the fixtures still agree with flexarm's
finite-element reference. They need the optional extra ``peers`` (``mujoco``,
``exudyn``); nothing in ``src/flexarm`` imports them.

- :mod:`.skeleton` — the description at a pose as world-frame data both engines use:
  joint origins and axes, rigid bodies (hubs, counterweights, payloads) and the links'
  section properties. Taken from the description only (no assumed modes).
- :mod:`.exudyn_arm` — links as chains of 3D geometrically exact (Simo-Reissner) beam
  elements, rigid bodies on their nodes, joints locked or revolute with the servo law.
- :mod:`.mujoco_arm` — links as chains of rigid segments (rigid finite elements) joined by
  three rotational springs each (EI/h, EI/h, GJ/h), the servo as two actuators per joint.
- :mod:`.task` — the common closed-loop task (the paper's circle under the joint P loop),
  the accuracy measure and the choice of the converged levels (pure Python).
"""
