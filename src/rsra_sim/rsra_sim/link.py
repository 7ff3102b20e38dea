"""The command path into the plant: a link model, the held command and the command age (no ROS).

A hardware-in-the-loop rig sees latency, jitter and loss on the link between the flight
computer and the simulator. This kernel has no netem, so they are modelled here, where the
rig sees them: between the command intake and the mixer (:class:`CommandPath`, used by the
simulator node's loops and, through :meth:`rsra_sim.simulation.SimulatorCore.apply`, by every
in-process run, so both deliver the same commands for a seed).

Timing convention (both clock modes). The simulator mixes into step j every command that
arrived before the tick that applies step j (tick j+1 of the real-time loop): a command
answering step k that arrives ``c`` seconds after tick k is *due* at step
``k + floor(c / dt)`` (lockstep: ``c = 0``). The link adds its delay
``d = latency_s + jitter_s * U`` (U uniform in [0, 1)) to ``c``; the command is lost with
probability ``loss``. Commands arrive in order: a command is never due before the one sent
before it (head-of-line, as on a reliable in-order link), and of several due at a step the
newest wins. A step with no new command leaves the last one held (the mixer's hold; after
``stale_after_steps`` it goes stale).

The draws are a pure function of ``(seed, source, k)`` (:func:`link_uniform`, SplitMix64),
not of the order in which commands arrive, so the same seed gives the same schedule in
process and on the node graph (and a missing message on DDS does not shift the stream).

:class:`CommandAge` counts, per applied step j, how late the oldest command in the mix is:
its age ``j - k`` past the schedule (``pipeline_steps``): 0 on time, 1 one step late, 2+,
over the sources that have delivered.
:class:`HeldPredictor` (``actuation.missed_command: advance_nrev``, used by the mixer)
replaces a held command by one whose N/rev part has moved on in phase by ``w dt`` per missed
step, for up to ``max_steps`` missed steps.
"""
from __future__ import annotations

import math
import zlib
from collections import deque
from dataclasses import dataclass
from typing import Mapping

import numpy as np

__all__ = ["LinkSpec", "link_uniform", "LinkModel", "CommandAge", "HeldPredictor",
           "CommandPath", "MISSED_COMMAND_MODES", "source_id"]

#: ``actuation.missed_command``: what a step without a new command applies
MISSED_COMMAND_MODES = ("hold", "advance_nrev")
_M64 = (1 << 64) - 1


@dataclass(frozen=True)
class LinkSpec:
    """``actuation.link``: the modelled link on the command path.

    Attributes
    ----------
    latency_s : float
        Fixed delay added to every command [s] (>= 0).
    jitter_s : float
        Extra delay, uniform in [0, jitter_s) per command [s] (>= 0).
    loss : float
        Probability that a command is lost, in [0, 1).
    seed : int
        Seed of the draws (independent of the simulator's noise seed).

    Raises
    ------
    ValueError
        On construction, if ``latency_s`` or ``jitter_s`` is negative or not finite, or
        ``loss`` is outside [0, 1) or not finite.
    """

    latency_s: float = 0.0
    jitter_s: float = 0.0
    loss: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("latency_s", "jitter_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be a finite value >= 0, got {v!r}")
        if not (math.isfinite(self.loss) and 0.0 <= self.loss < 1.0):
            raise ValueError(f"loss must be in [0, 1), got {self.loss!r}")

    @property
    def enabled(self) -> bool:
        """Whether the link does anything: a latency, a jitter or a loss above zero."""
        return self.latency_s > 0.0 or self.jitter_s > 0.0 or self.loss > 0.0


def _mix64(z: int) -> int:
    """SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijection on 64-bit words."""
    z = (z + 0x9E3779B97F4A7C15) & _M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
    return z ^ (z >> 31)


def source_id(source: str) -> int:
    """A fixed 32-bit id in [0, 2**32) of a source name (CRC-32: the same in every process)."""
    return zlib.crc32(source.encode())


def link_uniform(seed: int, source: str, k: int, stream: int) -> float:
    """Uniform draw in [0, 1), a pure function of ``(seed, source, step k, stream)`` (SplitMix64).

    Parameters
    ----------
    seed : int
        Link seed (taken modulo 2**64).
    source : str
        Command source name.
    k : int
        Step the command answers.
    stream : int
        0: the loss draw, 1: the jitter draw.

    Returns
    -------
    float
        In [0, 1), 53-bit resolution.
    """
    z = _mix64(_mix64(_mix64(seed & _M64) ^ source_id(source)) ^ (k & _M64))
    return (_mix64(z ^ stream) >> 11) * (1.0 / (1 << 53))


class LinkModel:
    """Per-source delay line (see module docstring).

    Parameters
    ----------
    spec : LinkSpec
    dt : float
        Step period [s].
    uniform : callable (source, k, stream) -> float in [0, 1), optional
        The draws; default :func:`link_uniform` with ``spec.seed`` (tests pass their own).
    min_steps : int
        The pipeline: a command answering step k is never due before step k + min_steps
        (``actuation.pipeline_steps``; a fixed delay that absorbs up to that many periods of
        lateness, see :class:`CommandPath`).
    """

    def __init__(self, spec: LinkSpec, dt: float, uniform=None, min_steps: int = 0):
        self.spec = spec
        self.dt = float(dt)
        self.min_steps = int(min_steps)
        self._uniform = uniform or (lambda s, k, i: link_uniform(spec.seed, s, k, i))
        self.reset()

    def reset(self) -> None:
        """Empty every source's queue and zero the ``sent`` and ``lost`` counts."""
        self._queue: dict[str, deque] = {}
        self._last_due: dict[str, int] = {}
        self.sent = 0
        self.lost = 0

    def due_step(self, source: str, k: int, offset_s: float = 0.0) -> int | None:
        """The step from which the command answering step k is applied, or None if lost.

        Parameters
        ----------
        source : str
        k : int
            Step the command answers.
        offset_s : float
            How long after tick k it reached the simulator [s].

        Returns
        -------
        int or None
            ``k + max(min_steps, floor(d / dt))`` with ``d = offset_s + latency + jitter``,
            never before the source's last due step (in-order delivery); None if the loss
            draw lost it.
        """
        s = self.spec
        lost = self._uniform(source, k, 0) < s.loss if s.loss > 0.0 else False
        if lost:
            return None
        d = offset_s + s.latency_s + (s.jitter_s * self._uniform(source, k, 1)
                                      if s.jitter_s > 0.0 else 0.0)
        due = k + max(self.min_steps, int(math.floor(d / self.dt + 1e-9)))
        return max(due, self._last_due.get(source, due))   # in order: never before the last

    def send(self, source: str, k: int, u, offset_s: float = 0.0, now: int | None = None) -> None:
        """Queue the command ``u`` (m,) [rad] answering step k of ``source``, or count it lost.

        ``offset_s``: how long after tick k it reached the simulator [s] (lockstep 0); ``now``:
        the step being applied (a command is never due before it).
        """
        self.sent += 1
        due = self.due_step(source, k, offset_s)
        if due is None:
            self.lost += 1
            return
        if now is not None and due < now:
            due = now
        self._last_due[source] = due
        self._queue.setdefault(source, deque()).append((due, k, np.array(u, dtype=float)))

    def receive(self, source: str, j: int):
        """The newest command of ``source`` due by step j; older due ones are dropped.

        Parameters
        ----------
        source : str
        j : int
            The step being applied.

        Returns
        -------
        tuple (int, ndarray) or None
            ``(k, u)``: the step it answers and the command; None if none is due.
        """
        q = self._queue.get(source)
        out = None
        while q and q[0][0] <= j:
            out = q.popleft()
        return None if out is None else (out[1], out[2])

    def sources(self) -> list:
        """The sources (list of str) that have sent at least one command, lost ones included."""
        return list(self._queue)

    def pending(self, source: str) -> int:
        """Number (int) of commands of ``source`` queued and not yet received."""
        q = self._queue.get(source)
        return len(q) if q else 0


class CommandAge:
    """Counts of the applied command's lateness per step: [0, 1, >= 2 steps late].

    Lateness = age - ``nominal``: the age (applied step minus the step the oldest command
    in the mix answered) past the schedule (the pipeline's fixed delay, 0 without one).

    Parameters
    ----------
    nominal : int
        The scheduled age [steps].

    Attributes
    ----------
    counts : list of 3 int
        Steps on time, one step late, two or more late.
    """

    def __init__(self, nominal: int = 0):
        self.nominal = int(nominal)
        self.reset()

    def reset(self) -> None:
        """Zero the counts and forget every source's held command."""
        self.counts = [0, 0, 0]
        self._held: dict[str, int] = {}     # source -> step its held command answered

    def delivered(self, source: str, k: int) -> None:
        """Record that ``source``'s held command now answers step ``k``."""
        self._held[source] = k

    def count(self, j: int) -> int:
        """Count step j (after its deliveries).

        Parameters
        ----------
        j : int
            The applied step.

        Returns
        -------
        int
            Its lateness [steps] (>= 0), or -1 (not counted) when nothing has been delivered.
        """
        if not self._held:
            return -1
        late = max(0, j - min(self._held.values()) - self.nominal)
        self.counts[late if late < 2 else 2] += 1
        return late


class HeldPredictor:
    """A missed command's N/rev part advanced in phase instead of held (``advance_nrev``).

    Per source the N/rev content of the delivered commands is demodulated,
    ``c1 <- c1 + alpha (u exp(-i w j dt) - c1)``, ``c <- c + alpha (c1 - c)`` (two
    first-order low-passes of time constant ``tau_s``: the image at -2 w is down by
    ``(alpha / |1 - (1 - alpha) exp(-2 i w dt)|)^2``, 6e-4 at 5/rev and 500 Hz), so
    ``n_j = 2 Re(c exp(i w j dt))`` is its N/rev part. A command missed at step j, the last
    one delivered at j0, is ``u_j0 + n_j - n_j0``: the held command with its N/rev phase
    moved on by ``w dt`` per missed step, the rest (low frequency, noise) held. Used once
    the demodulator has seen ``5 tau_s`` of commands, for at most ``max_steps`` missed
    steps in a row (the mixer's ``stale_after_steps``: then the source goes stale as
    usual).

    Parameters
    ----------
    omega_nrev_rad_s : float
        N/rev frequency w [rad/s].
    dt : float
        Step [s], > 0.
    max_steps : int
        Most missed steps in a row that are predicted.
    tau_s : float
        Demodulator time constant [s], > 0.

    Notes
    -----
    Extrapolating the whole command through a DC + N/rev recurrence would also be exact
    for the N/rev part but amplifies broadband content such as sensor noise carried
    through the rotor-state gains about 8 times near Nyquist.
    """

    def __init__(self, omega_nrev_rad_s: float, dt: float, max_steps: int, tau_s: float = 0.2):
        self.w = float(omega_nrev_rad_s)
        self.dt = float(dt)
        self.alpha = 1.0 - math.exp(-self.dt / tau_s)
        self.warm_steps = int(math.ceil(5.0 * tau_s / self.dt))
        self.max_steps = int(max_steps)
        self.reset()

    def reset(self) -> None:
        """Forget every source's demodulator and last command; zero ``predicted``."""
        self._c1: dict[str, np.ndarray] = {}     # source -> (m,) first low-pass stage
        self._c: dict[str, np.ndarray] = {}      # source -> (m,) complex N/rev phasor / 2
        self._last: dict[str, tuple] = {}        # source -> (j0, u_j0)
        self._seen: dict[str, int] = {}
        self.predicted = 0

    def _rot(self, j: int) -> complex:
        return complex(math.cos(self.w * j * self.dt), math.sin(self.w * j * self.dt))

    def delivered(self, source: str, u, j: int) -> None:
        """Feed the command ``u`` (m,) [rad] delivered at step ``j`` to ``source``'s demodulator."""
        u = np.asarray(u, dtype=float)
        c = self._c.get(source)
        if c is None:
            c = self._c[source] = np.zeros(u.size, dtype=complex)
            self._c1[source] = np.zeros(u.size, dtype=complex)
        c1 = self._c1[source]
        c1 += self.alpha * (u * self._rot(j).conjugate() - c1)
        c += self.alpha * (c1 - c)
        self._last[source] = (j, u.copy())
        self._seen[source] = self._seen.get(source, 0) + 1

    def advance(self, source: str, j: int):
        """The last delivered command with its N/rev part moved on to step j (unbounded ``j - j0``).

        Returns
        -------
        ndarray, shape (m,) or None
            [rad]; None if not warmed up or nothing delivered.
        """
        last = self._last.get(source)
        if last is None or self._seen[source] < self.warm_steps:
            return None
        j0, u0 = last
        return u0 + 2.0 * (self._c[source] * (self._rot(j) - self._rot(j0))).real

    def predict(self, source: str, j: int):
        """The command for missed step j of ``source``, or None (hold).

        Returns
        -------
        ndarray, shape (m,) or None
            :meth:`advance` for ``0 < j - j0 <= max_steps`` once warmed up (counted in
            ``predicted``); else None.
        """
        last = self._last.get(source)
        if last is None or not 0 < j - last[0] <= self.max_steps:
            return None
        u = self.advance(source, j)
        if u is not None:
            self.predicted += 1
        return u


class CommandPath:
    """Link model + pipeline + command age between the intake and the mixer.

    The missed-command policy (``advance_nrev``) lives in the mixer
    (:class:`rsra_sim.actuation.Actuation`), beside the hold and the staleness it replaces.

    Parameters
    ----------
    link : LinkSpec or None
    dt : float
        Step period [s].
    pipeline_steps : int
        The two-tick pipeline (1): the command answering step k is applied from step
        k + 1 (at tick k + 2 of the real-time loop), so one that arrives up to a period
        late is still on time; a fixed delay the controller's design compensates
        (``controller.loop_delay_steps`` + 1). 0: applied at step k when it arrived in
        time.
    """

    def __init__(self, link: LinkSpec | None, dt: float, pipeline_steps: int = 0):
        self.pipeline_steps = int(pipeline_steps)
        on = (link is not None and link.enabled) or self.pipeline_steps > 0
        self.link = (LinkModel(link if link is not None else LinkSpec(), dt,
                               min_steps=self.pipeline_steps) if on else None)
        self.age = CommandAge(nominal=self.pipeline_steps)
        #: the fixed delay of the path [steps] (the pipeline, the link's latency): the one
        #: the design compensates; a command answering step k is *meant for* step k + this
        self.schedule_steps = max(self.pipeline_steps, int(math.floor(
            (link.latency_s if link is not None else 0.0) / dt + 1e-9)))
        #: source -> the step the command delivered by the last :meth:`deliver` was meant for
        self.meant: dict = {}

    def reset(self) -> None:
        """Reset the link, the command age and :attr:`meant`."""
        if self.link is not None:
            self.link.reset()
        self.age.reset()
        self.meant = {}

    def deliver(self, j: int, cmds: Mapping, sent: Mapping | None = None,
                offsets_s: Mapping | None = None) -> Mapping:
        """The commands mixed into step j, from the ones that reached the intake for it.

        Counts step j's command age and records in :attr:`meant` the step each delivered
        command was meant for (a late one, e.g. from a stalled node's backlog, is meant for
        an earlier step than j).

        Parameters
        ----------
        j : int
            The step being applied.
        cmds : Mapping
            source -> command (m,) [rad] or None (nothing new).
        sent : Mapping, optional
            source -> step each command answers (default j).
        offsets_s : Mapping, optional
            source -> arrival after its step's tick [s] (default 0).

        Returns
        -------
        Mapping
            source -> command delivered for step j. Without a link or pipeline it is ``cmds``
            itself (None entries included); else a new dict of the commands due.
        """
        link = self.link
        age = self.age
        meant = self.meant
        meant.clear()
        lag = self.schedule_steps
        if link is None:
            for s, u in cmds.items():
                if u is not None:
                    k = j if sent is None else sent.get(s, j)
                    age.delivered(s, k)
                    meant[s] = min(j, k + lag)
            age.count(j)
            return cmds
        for s, u in cmds.items():
            if u is None:
                continue
            k = j if sent is None else sent.get(s, j)
            off = 0.0 if offsets_s is None else offsets_s.get(s, 0.0)
            link.send(s, k, u, off, now=j)
        out = {}
        for s in link.sources():
            got = link.receive(s, j)
            if got is not None:
                out[s] = got[1]
                age.delivered(s, got[0])
                meant[s] = min(j, got[0] + lag)
        age.count(j)
        return out
