"""The live view's derived channels, computed from the run's samples (pure numpy, no ROS).

:class:`Derived` takes decoded samples in step order (rotor reference, sensed and truth
accelerations, the controller's command, its switch-on) and returns the JSON messages of
the derived topics (:data:`DERIVED_TOPICS`), each a ``(topic, dict)``:

``/rsra/live/nrev/truth`` and ``/rsra/live/nrev/sensed``
    once per completed revolution: per acceleration axis the N/rev and 2N/rev amplitude over
    that revolution (:mod:`.envelope`, the fit of ``rsra analyze``) and ``before``, the N/rev
    amplitude of the last revolution that ended at or before switch-on.
``/rsra/live/command_nrev``
    once per revolution: the controller's N/rev (and 2N/rev) command amplitude per channel
    [rad] and its authority limit [rad].
``/rsra/live/traces``
    batches of per-step p_dot, q_dot, w_dot for the dashboard's scrolling traces: sensed at
    ``t``, and the truth mean over each step at ``truth_t`` (step times) [s].
``/rsra/live/status`` (built by the server, which owns the counters)
``/rsra/live/link``
    the HIL link state, published as given (:meth:`Derived.link`); absent without ``--hil``.
"""
from __future__ import annotations

import numpy as np

from rsra_common.interfaces import ACCEL_FIELDS, CONTROL_NAMES

from .envelope import ChannelEnvelope, Revolution, RevolutionClock

__all__ = ["Derived", "NREV_TRUTH", "NREV_SENSED", "COMMAND_NREV", "TRACES", "STATUS", "LINK",
           "DERIVED_TOPICS", "TRACE_AXES"]

NREV_TRUTH = "/rsra/live/nrev/truth"
NREV_SENSED = "/rsra/live/nrev/sensed"
COMMAND_NREV = "/rsra/live/command_nrev"
TRACES = "/rsra/live/traces"
STATUS = "/rsra/live/status"
LINK = "/rsra/live/link"
TRACE_AXES = ("p_dot", "q_dot", "w_dot")
_TRACE_IDX = [ACCEL_FIELDS.index(a) for a in TRACE_AXES]

_NUM = {"type": "number"}
_LEVEL = {"type": "object", "properties": {"n_rev": _NUM, "two_n_rev": _NUM,
                                           "before": {"type": ["number", "null"]}}}
_WINDOW = {"revolution": {"type": "integer"}, "t0": _NUM, "t1": _NUM, "samples": {"type": "integer"},
           "omega_rad_s": _NUM, "n_blades": {"type": "integer"},
           "switch_on_s": {"type": ["number", "null"]}, "switched_on": {"type": "boolean"}}
#: JSON schema of each derived topic (advertised to Foxglove; titles name the schema).
DERIVED_TOPICS = {
    NREV_TRUTH: {"title": "rsra_live.NRevEnvelope", "type": "object", "properties": {
        "channel": {"type": "string"}, **_WINDOW, **{ax: _LEVEL for ax in ACCEL_FIELDS}}},
    NREV_SENSED: {"title": "rsra_live.NRevEnvelope", "type": "object", "properties": {
        "channel": {"type": "string"}, **_WINDOW, **{ax: _LEVEL for ax in ACCEL_FIELDS}}},
    COMMAND_NREV: {"title": "rsra_live.CommandNRev", "type": "object", "properties": {
        **_WINDOW, **{c: {"type": "object", "properties": {
            "n_rev": _NUM, "two_n_rev": _NUM, "limit": {"type": ["number", "null"]}}}
            for c in CONTROL_NAMES}}},
    TRACES: {"title": "rsra_live.Traces", "type": "object", "properties": {
        "t": {"type": "array", "items": _NUM}, "truth_t": {"type": "array", "items": _NUM},
        **{f"{ch}_{ax}": {"type": "array", "items": _NUM}
           for ch in ("sensed", "truth") for ax in TRACE_AXES}}},
    STATUS: {"title": "rsra_live.Status", "type": "object", "properties": {
        "step": {"type": "integer"}, "t": _NUM, "duration_s": _NUM, "progress": _NUM,
        "switch_on_s": {"type": ["number", "null"]}, "frames_in": {"type": "integer"},
        "frames_forwarded": {"type": "integer"}, "frames_dropped": {"type": "integer"},
        "steps_missed": {"type": "integer"},
        "clients": {"type": "integer"}, "finished": {"type": "boolean"}}},
    LINK: {"title": "rsra_live.LinkState", "type": "object", "properties": {}},
}


class Derived:
    """Online state of the derived channels.

    Parameters
    ----------
    limits : sequence of 4 float, optional
        The controller's authority per channel (CONTROL_NAMES order) [rad].
    trace_batch : int
        Steps per ``/rsra/live/traces`` message.
    """

    #: Most samples per trace message (the dashboard shows the last 2 s).
    TRACE_KEEP = 1000

    def __init__(self, limits=None, trace_batch: int = 25):
        self.clock = RevolutionClock()
        self.env = {"truth": ChannelEnvelope(self.clock, 6), "sensed": ChannelEnvelope(self.clock, 6)}
        self.cmd = ChannelEnvelope(self.clock, 4)
        self.limits = None if limits is None else [float(v) for v in limits]
        self.switch_on_s: float | None = None
        self.before: dict = {"truth": None, "sensed": None}
        self.last: dict = {}                    # topic -> last message (status, dashboard start)
        self.step = -1
        self.t = 0.0
        self._trace_batch = trace_batch
        self._tr: dict = {"t": [], "truth_t": [],
                          **{f"{c}_{a}": [] for c in ("sensed", "truth") for a in TRACE_AXES}}

    # -- inputs (each returns the messages it completed) ------------------------------------
    def rotor(self, t: float, azimuth: float, omega: float, n_blades: int) -> list:
        """Take a RotorState sample (the revolution clock); completes no message.

        Parameters
        ----------
        t : float
            Sample time [s].
        azimuth : float
            Blade-1 azimuth [rad].
        omega : float
            Rotor speed [rad/s]; a sample with ``omega <= 0`` or ``n_blades <= 0`` is ignored.
        n_blades : int
            Blade count N.

        Returns
        -------
        list
            Always empty.
        """
        self.clock.set_rotor(t, azimuth, omega, n_blades)
        return []

    def controller(self, t: float, enabled: bool) -> list:
        """Take a ControllerStatus sample; the first ``enabled`` one sets the switch-on time.

        Parameters
        ----------
        t : float
            Sample time [s].
        enabled : bool
            The controller's ``enabled`` flag.

        Returns
        -------
        list
            Always empty.
        """
        if enabled and self.switch_on_s is None:
            self.switch_on_s = float(t)
        return []

    def sensed(self, step, t, accel) -> list:
        """Take accelerometer samples; returns the messages they completed.

        Parameters
        ----------
        step : int or array_like, shape (n,)
            Step number(s); the last one becomes the current step.
        t : float or array_like, shape (n,)
            Sample times [s], increasing.
        accel : array_like, shape (n, 6)
            Accelerations in ACCEL_FIELDS order (ft/s^2, rad/s^2).

        Returns
        -------
        list of (str, dict)
            ``/rsra/live/nrev/sensed`` per completed revolution, and a ``/rsra/live/traces``
            batch once ``trace_batch`` steps are buffered.

        Raises
        ------
        ValueError
            ``accel`` does not reshape to (n, 6) with n the number of steps.
        """
        steps = np.atleast_1d(step)
        a = np.asarray(accel, float).reshape(len(steps), 6)
        tt = np.atleast_1d(np.asarray(t, float))
        self.step, self.t = int(steps[-1]), float(tt[-1])
        out = self._revs("sensed", self.env["sensed"].add(tt, a))
        tr = self._tr
        tr["t"].extend(tt.tolist())
        for i, ax in zip(_TRACE_IDX, TRACE_AXES):
            tr[f"sensed_{ax}"].extend(a[:, i].tolist())
        if len(tr["t"]) >= self._trace_batch:
            out.append(self._flush_traces())
        return out

    def truth(self, step, t_step, samples, sample_period_s) -> list:
        """Take truth samples; returns the ``/rsra/live/nrev/truth`` messages they completed.

        Sample j of step k is placed at ``t_k + (j + 1/2) sample_period_s`` (the analysis's
        truth series); the step means of p_dot, q_dot, w_dot go to the traces.

        Parameters
        ----------
        step : int or array_like, shape (n,)
            Step number(s).
        t_step : float or array_like, shape (n,)
            Step times t_k [s].
        samples : array_like, shape (n, M, 6)
            Sub-step accelerations in ACCEL_FIELDS order.
        sample_period_s : float or array_like, shape (n,)
            Sub-step period [s], broadcast over the steps.

        Returns
        -------
        list of (str, dict)
            One message per completed revolution.

        Raises
        ------
        ValueError
            ``samples`` does not reshape to (n, M, 6), or ``sample_period_s`` does not broadcast
            to (n,).
        """
        steps = np.atleast_1d(step)
        s = np.asarray(samples, float)
        s = s.reshape((len(steps),) + s.shape[-2:])
        tk = np.atleast_1d(np.asarray(t_step, float))
        sp = np.broadcast_to(np.asarray(sample_period_s, float), tk.shape)
        m = s.shape[1]
        t = (tk[:, None] + sp[:, None] * (np.arange(m)[None, :] + 0.5)).ravel()
        means = s[:, :, _TRACE_IDX].mean(axis=1)
        self._tr["truth_t"].extend(tk.tolist())
        for j, ax in enumerate(TRACE_AXES):
            self._tr[f"truth_{ax}"].extend(means[:, j].tolist())
        return self._revs("truth", self.env["truth"].add(t, s.reshape(-1, 6)))

    def command(self, t, u) -> list:
        """Take the controller's swashplate command(s); returns the messages they completed.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Command times [s], increasing.
        u : array_like, shape (n, 4)
            Commands in COMMAND_FIELDS order [rad].

        Returns
        -------
        list of (str, dict)
            ``/rsra/live/command_nrev`` per completed revolution.

        Raises
        ------
        ValueError
            ``u`` does not reshape to (n, 4).
        """
        tt = np.atleast_1d(np.asarray(t, float))
        return [self._command_msg(r) for r in self.cmd.add(tt, np.asarray(u, float).reshape(len(tt), 4))]

    def link(self, state: dict) -> list:
        """The HIL link state (``--hil``), forwarded as given.

        Parameters
        ----------
        state : dict
            JSON-ready link state (copied, not checked).

        Returns
        -------
        list of (str, dict)
            The one ``/rsra/live/link`` message.
        """
        return [(LINK, dict(state))]

    def flush(self) -> list:
        """Messages still buffered (the traces' partial batch)."""
        return [self._flush_traces()] if self._tr["t"] else []

    # -- messages ------------------------------------------------------------------------
    def _window(self, r: Revolution) -> dict:
        on = self.switch_on_s
        return {"revolution": r.index, "t0": r.t0, "t1": r.t1, "samples": r.samples,
                "omega_rad_s": self.clock.omega, "n_blades": self.clock.n_blades,
                "switch_on_s": on, "switched_on": on is not None and r.t0 >= on}

    def _revs(self, channel: str, revs: list) -> list:
        out = []
        for r in revs:
            on = self.switch_on_s
            if on is None or r.t1 <= on + 1e-9:
                self.before[channel] = r.n_rev
            b = self.before[channel]
            msg = {"channel": channel, **self._window(r)}
            for i, ax in enumerate(ACCEL_FIELDS):
                msg[ax] = {"n_rev": float(r.n_rev[i]), "two_n_rev": float(r.two_n_rev[i]),
                           "before": None if b is None or on is None else float(b[i])}
            topic = NREV_TRUTH if channel == "truth" else NREV_SENSED
            self.last[topic] = msg
            out.append((topic, msg))
        return out

    def _command_msg(self, r: Revolution):
        msg = self._window(r)
        for i, c in enumerate(CONTROL_NAMES):
            msg[c] = {"n_rev": float(r.n_rev[i]), "two_n_rev": float(r.two_n_rev[i]),
                      "limit": None if self.limits is None else self.limits[i]}
        self.last[COMMAND_NREV] = msg
        return COMMAND_NREV, msg

    def _flush_traces(self):
        tr = self._tr
        keep = self.TRACE_KEEP                 # a long batch (in-process) keeps its newest
        msg = {k: v[-keep:] for k, v in tr.items()}
        for v in tr.values():
            v.clear()
        return TRACES, msg
