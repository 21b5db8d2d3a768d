"""The sampled-data control loop: sample, compute, hold, integrate.

Every sample period ``T`` the loop reads the sensors, calls ``controller.step(t, y)`` and
holds the command (zero-order hold) while the plant integrates (``plant.advance(u, .)``),
as the paper's dSPACE board does at 0.01 s (paper, section 2). The same controller object
could drive the rig: it only sees the sensor readings.

Computation delay ``delay`` [s]: the command computed from the samples at ``t_k`` reaches
the actuator at ``t_k + delay``; until then the previous command stays on (``delay = T``:
the classic one-sample delay; ``0 < delay < T``: a fraction; any multiple works).
Commands before the first computed one are zero.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from flexarm.errors import FlexarmError, require_nonnegative, require_positive

DEFAULT_PERIOD = 0.01
"""Sample period of the paper's dSPACE loop [s] (section 2)."""


@dataclass
class LoopLog:
    """Everything the loop recorded, one row per sample instant.

    Attributes
    ----------
    t : (K,) sample times [s].
    commands : (K, n_inputs) command computed at each sample (before any delay) — joint
        torques [N m] or joint velocity commands [rad/s], as the plant's actuators define.
    applied : (K, n_inputs) command acting on the plant just after ``t`` (after delay).
    measurements : dict sensor name -> (K, ...) readings the controller saw.
    q, qd : (K, n_joints) true joint angles [rad] and rates [rad/s].
    tip : (K, 3) true tip position [m].
    strain : (K, n_links, 3) true root strains [-].
    delta : (K, n_modes) true modal coordinates (empty if the plant has none).
    x : (K, nx) true full state.
    period : sample period T [s]; delay : computation delay [s].
    """

    t: np.ndarray
    commands: np.ndarray
    applied: np.ndarray
    measurements: dict[str, np.ndarray] = field(default_factory=dict)
    q: np.ndarray | None = None
    qd: np.ndarray | None = None
    tip: np.ndarray | None = None
    strain: np.ndarray | None = None
    delta: np.ndarray | None = None
    x: np.ndarray | None = None
    period: float = DEFAULT_PERIOD
    delay: float = 0.0

    @property
    def fs(self) -> float:
        """Sample rate [Hz]."""
        return 1.0 / self.period

    def to_simulation_log(self):
        """The true signals as a :class:`flexarm.sim.log.SimulationLog` (for CSV/NPZ),
        with the applied commands as ``u``; needs ``x`` = [q_full, qd_full] from the plant."""
        from flexarm.sim.log import SimulationLog

        if self.x is None or self.q is None:
            raise FlexarmError("the plant logged no full state x; cannot build a SimulationLog")
        nq = self.x.shape[1] // 2
        strain = self.strain if self.strain is not None else np.zeros((len(self.t), 0, 3))
        tip = self.tip if self.tip is not None else np.full((len(self.t), 3), np.nan)
        return SimulationLog(t=self.t, q=self.x[:, :nq], qd=self.x[:, nq:], tip=tip,
                             strain=strain, u=self.applied, n_joints=self.q.shape[1],
                             meta={"period": self.period, "delay": self.delay})

    def after(self, t_start: float) -> LoopLog:
        """The part of the log with ``t >= t_start`` (e.g. to drop a start transient)."""
        m = self.t >= t_start - 1e-12
        return LoopLog(
            t=self.t[m], commands=self.commands[m], applied=self.applied[m],
            measurements={k: v[m] for k, v in self.measurements.items()},
            **{k: (None if getattr(self, k) is None else getattr(self, k)[m])
               for k in ("q", "qd", "tip", "strain", "delta", "x")},
            period=self.period, delay=self.delay,
        )


def run_loop(plant, controller, duration: float, sensors: Sequence | Mapping = (),
             period: float = DEFAULT_PERIOD, delay: float = 0.0, x0=None, t0: float = 0.0,
             seed: int | None = None, reset_plant: bool = True) -> LoopLog:
    """Run ``controller`` on ``plant`` in a sampled-data loop for ``duration`` seconds.

    Parameters
    ----------
    plant : flexarm.sim.plant.Plant
        Advanced with ``plant.advance(u, dt)`` (u held over dt).
    controller : flexarm.control.base.Controller
        ``reset()`` is called once, then ``step(t, measurement) -> u`` every period.
    duration : float
        Simulated time [s]; ``round(duration / period)`` samples are taken.
    sensors : sequence of Sensor or dict name -> Sensor
        The measurement handed to the controller is ``{sensor.name: reading}``; it also
        always holds ``"t"``.
    period : float
        Sample period T [s] (default 0.01 s, the paper's).
    delay : float
        Computation delay [s] (>= 0), see the module notes.
    x0, t0 : initial state (None: the plant's default rest state) and time [s].
    seed : int, optional
        If given, every sensor is reset with its own stream spawned from this seed
        (:class:`numpy.random.SeedSequence`); otherwise each uses its own seed.
    reset_plant : bool
        Call ``plant.reset(x0, t0)`` first (default True).

    Returns
    -------
    LoopLog
    """
    T = require_positive("period", period)
    delay = require_nonnegative("delay", delay)
    duration = require_positive("duration", duration)
    if isinstance(sensors, Mapping):
        sensors = list(sensors.values())
    sensors = list(sensors)
    names = [s.name for s in sensors]
    if len(set(names)) != len(names) or "t" in names:
        raise FlexarmError(f"sensor names must be unique and not 't', got {names}")
    n_steps = int(round(duration / T))
    if n_steps < 1:
        raise FlexarmError(f"duration {duration} s is shorter than one period {T} s")
    if reset_plant:
        plant.reset(x0, t0)
    if seed is not None:
        children = np.random.SeedSequence(seed).spawn(len(sensors))
        for s, ss in zip(sensors, children):
            s.reset(int(ss.generate_state(1)[0]))
    else:
        for s in sensors:
            s.reset()
    controller.reset()
    n_u = int(plant.n_inputs)
    ratio = delay / T
    m = int(np.floor(ratio + 1e-9))
    r = (ratio - m) * T
    if r <= 1e-9 * T:
        r = 0.0
    # history[-1] = u_k, history[-1-m] = u_{k-m}, history[-2-m] = u_{k-m-1}; zeros before
    history: deque = deque([np.zeros(n_u)] * (m + 2), maxlen=m + 2)

    ts = np.empty(n_steps)
    cmds = np.empty((n_steps, n_u))
    applied = np.empty((n_steps, n_u))
    meas: dict[str, list] = {n: [] for n in names}
    rec: dict[str, list] = {k: [] for k in ("q", "qd", "tip", "strain", "delta", "x")}
    t = float(t0)
    for k in range(n_steps):
        t = t0 + k * T
        out = plant.outputs()
        for key in rec:
            if key in out and out[key] is not None:
                rec[key].append(np.array(out[key], dtype=float))
        y = {"t": np.array(t)}
        for s in sensors:
            y[s.name] = np.asarray(s.measure(t, out), dtype=float)
            meas[s.name].append(y[s.name])
        u = np.asarray(controller.step(t, y), dtype=float).reshape(-1)
        if u.shape != (n_u,):
            raise FlexarmError(f"controller returned {u.shape[0]} commands, the plant takes {n_u}")
        if not np.all(np.isfinite(u)):
            raise FlexarmError(f"controller returned a non-finite command at t = {t:.4f} s")
        ts[k] = t
        cmds[k] = u
        history.append(u)
        if r == 0.0:
            applied[k] = history[-1 - m]
            plant.advance(history[-1 - m], T)
        else:
            applied[k] = history[-2 - m]
            plant.advance(history[-2 - m], r)
            plant.advance(history[-1 - m], T - r)
    return LoopLog(
        t=ts, commands=cmds, applied=applied,
        measurements={n: np.array(v) for n, v in meas.items()},
        **{k: (np.array(v) if len(v) == n_steps else None) for k, v in rec.items()},
        period=T, delay=delay,
    )
