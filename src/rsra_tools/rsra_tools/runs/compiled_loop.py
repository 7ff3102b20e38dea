"""The Python side of the compiled in-process loop: what it can serve, the cores' state packed
into the arrays the kernels of :mod:`rsra_tools.runs.inproc_kernel` step, and the loop object
:func:`rsra_tools.runs.inproc.run_inproc` drives in chunks.
"""
from __future__ import annotations

import math

import numpy as np

from .inproc_kernel import TWO_PI as _TWO_PI
from .inproc_kernel import run_steps, run_steps_be

__all__ = ["unsupported", "CompiledLoop", "azimuth_table"]


def unsupported(core, sas, ctrl, intake=None) -> str:
    """Why the compiled loop cannot run these cores ('' when it can).

    Parameters
    ----------
    core : rsra_sim.simulation.SimulatorCore
    sas : rsra_sim.sas.Sas or None
    ctrl : the supervised controller or None
    intake : callable or None
        ``run_inproc``'s command intake (any: not compiled).

    Returns
    -------
    str
        The first reason found, or '' when every part is served.
    """
    from rsra_sim.blade_element.plant import BladeElementPlant
    from rsra_sim.plant import LinearPlant
    from vibration_controller.control_law import AzimuthFilterBank, FilterBank
    from vibration_controller.controller import VibrationController
    st = core.settings
    act = core.actuation
    acc = core.accelerometer
    checks = (
        (intake is not None, "a command intake"),
        # Its fastmath kernel, compiled inside the loop, rounds differently in the last bit
        # from the plant's own step after the kernel's issue-30 changes (tests/
        # test_inproc_kernel.py caught it): until the two are one compiled entry again, the
        # blade-element plant runs the Python loop, bit for bit the node graph's.

        (type(core.plant) not in (LinearPlant, BladeElementPlant),
         f"plant {type(core.plant).__name__}"),
        (getattr(core.plant, "omega_ramp", None) is not None, "a rotor-speed ramp"),
        (acc._aa, "anti-alias accelerometer sampling"),
        (not acc._identity_lever, "an accelerometer off the c.g."),
        (core.excitation is not None, "an excitation"),
        (getattr(core, "stations", None) is not None, "the elastic fuselage's stations"),
        (core.command_path.link is not None, "a link model or pipeline"),
        (act.predictor is not None or act.servo is not None, "advance_nrev or a servo"),
        (set(act.sources) - {"sas", "vibration_controller"} != set(), "another source"),
        (ctrl is not None and not isinstance(ctrl, VibrationController),
         f"controller {type(ctrl).__name__}"),
    )
    for bad, why in checks:
        if bad:
            return why
    if ctrl is not None:
        if ctrl.settings.mode == "estimated_rotor" or ctrl.estimator is not None:
            return "the estimator"
        if not isinstance(ctrl.law.filters, (FilterBank, AzimuthFilterBank)):
            return f"filters {type(ctrl.law.filters).__name__}"
        if ctrl._servo is not None or ctrl.law.x_servo.size:
            return "a servo model in the controller"
    if not st.sensors.accelerometer.sampling == "mean_over_step":
        return "accelerometer sampling"
    return ""


def _plant_pack(core) -> tuple:
    p = core.plant
    n = core.model.n_states
    return (p._Md, p._T, p._z, p._nX, p._vel_idx, 1.0 / p.dt, p._truth_flat, p._v0, p._tmp,
            p._mean, p._mbc_take, p._mbc_rate_take, p.i_psi, n, p.airloads.azimuth0_rad,
            p.omega, p.dt, int(core.settings.sensors.azimuth_counts_per_rev),
            core._g_inv, core._g_idx, core._g_bound, p._truth)


def _be_pack(core) -> tuple:
    p = core.plant
    return (p.psi0, p.omega, p.dt, p.u_trim, p._uc, p._y, p._y_prev, int(p.nsub), p.P, p.seg,
            p.harm, p._samples, p._aux, p._W, p._mean, p._acc, p._x, p._mbc_now, p._rate_now,
            p._ref, p._mbc_ref, p._s1, p._s2, p._s3, p._knots, p._dy_end, p._truth,
            core._g_idx, core._g_bound, int(core.settings.sensors.azimuth_counts_per_rev))


def _sensor_pack(core) -> tuple:
    sm = core.sensor_model
    return (core.rng, sm._noise, sm._noise_scale, sm._if, sm._at_f, sm._at_b, sm._at_r,
            sm.fuselage, sm.blade_flap, sm.blade_flap_rate, sm.mbc, sm.mbc_rate, sm._winv,
            core._mbc, core._mbc_rate, sm._L, sm._dL, sm._tmp, bool(core.settings.blade_sensors))


def _accel_pack(core) -> tuple:
    a = core.accelerometer
    return (core.rng, a._std, a._noisy, a._noise, a.raw, a.output, core.truth_velocity,
            a._bias, a._lsb, a._ring, np.array([a._head], dtype=np.int64))


def _sas_pack(sas) -> tuple:
    if sas is None:
        return (False, np.zeros(4, np.int64), np.zeros(7))
    g = sas.gains
    return (bool(g.enabled), np.array(sas._i, dtype=np.int64),
            np.array([g.k_p, g.k_phi, g.k_q, g.k_theta, g.k_r, g.k_w, sas._alpha], float))


def azimuth_table(core, ctrl, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The azimuth-domain filters' matrices of steps 0 .. n - 1, precomputed.

    The published azimuth does not depend on the state (no ramp), so neither do
    ``AzimuthCheck``'s increments: the plant's azimuth ``psi0 + omega k dt``, quantised as
    the encoder does (``sensors.azimuth_counts_per_rev`` > 0), wrapped to [0, 2 pi), and
    its increments checked against ``0.5 .. 1.5`` of the nominal one.

    Parameters
    ----------
    core : rsra_sim.simulation.SimulatorCore
        The built simulator (plant, settings).
    ctrl : supervised controller
        With an :class:`~vibration_controller.control_law.AzimuthFilterBank` law.
    n : int
        Steps of the run.

    Returns
    -------
    (ndarray, ndarray)
        ``index`` (n,) int64 into the table, -1 where the check faults (step 0 included);
        ``table`` (K, nf, 6) of ``azimuth_filter_matrices`` per distinct increment.
    """
    from vibration_controller.control_law import azimuth_filter_matrices
    p = core.plant
    k = np.arange(n, dtype=float)
    az0 = p.psi0 if hasattr(p, "psi0") else p.airloads.azimuth0_rad
    psi = az0 + p.omega * k * p.dt                            # the plant's azimuth
    c = int(core.settings.sensors.azimuth_counts_per_rev)
    if c > 0:                                                 # sensors.encoder_azimuth
        q = 2.0 * math.pi / c
        psi = (np.floor(psi / q) + 0.5) * q
    az = np.remainder(psi, _TWO_PI)                           # SensorFrame.azimuth
    d = np.full(n, np.nan)
    x = az[1:] - az[:-1]
    # math.remainder(x, 2 pi) for |x| < 2 pi (exact: Sterbenz), ties to the even quotient 0
    d[1:] = np.where(x > math.pi, x - _TWO_PI, np.where(x < -math.pi, x + _TWO_PI, x))
    nom = ctrl._azimuth.dpsi_nominal
    ok = (d > 0.0) & (0.5 * nom <= d) & (d <= 1.5 * nom)
    keys, idx = np.unique(d[ok], return_inverse=True)
    index = np.full(n, -1, dtype=np.int64)
    index[ok] = idx
    f = ctrl.law.filters
    table = np.array([[azimuth_filter_matrices(h, z, g, f.omega0, float(dp))
                       for h, z, g in f._spec] for dp in keys], dtype=float)
    return index, table.reshape(len(keys), len(f._spec), 6)


def _ctrl_pack(ctrl, core, n: int) -> tuple:
    from rsra_tools.runs.inproc import FUSELAGE_TO_MODEL
    from vibration_controller.control_law import AzimuthFilterBank
    from types import SimpleNamespace
    if ctrl is None:
        z1, i1 = np.zeros(1), np.zeros(1, np.int64)
        f = SimpleNamespace(z=np.zeros(2), _src=i1, _a_prev=z1, Phi=np.zeros((2, 2)),
                            Gamma=np.zeros((2, 1)), _tmp=np.zeros(2))
        law = SimpleNamespace(filters=f, K=np.zeros((4, 4)), _x=np.zeros(4), rotor_idx=i1,
                              fuselage_idx=i1, n_model=2, _u=np.zeros(4), needs_fuselage=False)
        st = SimpleNamespace(stale_after_periods=0, enabled=False, switch_on_time_s=0.0,
                             filter_policy="reset", fade_time_s=0.0)
        sup = SimpleNamespace(u_raw=np.zeros(4), _out_mask=np.zeros(4), _rate_step=np.zeros(4),
                              _authority=np.zeros(4), u=np.zeros(4))
        T = 1.0
    else:
        law, st, sup, T = ctrl.law, ctrl.settings, ctrl.supervisor, ctrl.period_s
    f = law.filters
    az = isinstance(f, AzimuthFilterBank)
    index, table = azimuth_table(core, ctrl, n) if az else (np.zeros(1, np.int64),
                                                            np.zeros((1, 1, 6)))
    if az:      # the bank's Python state as arrays (z is its own array, kept equal to _zl)
        f = SimpleNamespace(z=f.z, _src=np.array(f._src, dtype=np.int64),
                            _a_prev=np.array(f._a_prev, dtype=float), Phi=np.zeros((2, 2)),
                            Gamma=np.zeros((2, 1)), _tmp=np.zeros(2))
    limit = st.stale_after_periods * T + 1e-9 * T
    policy = {"reset": 0, "warm": 1}.get(st.filter_policy, 2)
    return (np.zeros(6), np.zeros(8), FUSELAGE_TO_MODEL.astype(np.int64),
            bool(law.needs_fuselage), limit, bool(st.enabled), st.switch_on_time_s - 1e-9 * T,
            policy, T, f.z, f._src.astype(np.int64), f._a_prev, f.Phi, f.Gamma, f._tmp, law.K,
            sup.u_raw, law._x, law.rotor_idx.astype(np.int64),
            law.fuselage_idx.astype(np.int64), int(law.n_model), law._u, float(st.fade_time_s),
            sup._out_mask, sup._rate_step, sup._authority, sup.u, az, index, table)


def _act_pack(core) -> tuple:
    a = core.actuation
    names = list(a.sources)
    src_of = np.array([{"sas": 0, "vibration_controller": 1}.get(s, -1) for s in names],
                      dtype=np.int64)
    srcs = list(a.sources.values())
    value = np.array([s.value_l for s in srcs], dtype=float).reshape(len(srcs), a.m)
    return (a.trim, a.lo, a.hi, a.max_du, float(a.decay), float(a.lag_alpha), src_of, value,
            np.array([s.last_k for s in srcs], dtype=np.int64),
            np.array([s.decaying for s in srcs], dtype=bool), np.array(a._y_l, dtype=float),
            a.u, a.saturated, a.rate_limited)


def _rows_pack(out, record: bool) -> tuple:
    """The RunArrays rows the loop writes (dummies of the right kind where absent)."""
    def f(a, *shape):
        return a if (record and a is not None) else np.zeros((1,) + shape)
    sw = out.vib_switched_on if (record and out.vib_switched_on is not None) else \
        np.zeros(1, dtype=bool)
    N = out.n_blades
    return ((f(out.accel, 6), f(out.fuselage, 9), f(out.azimuth), f(out.omega),
             f(out.blade_flap, N), f(out.blade_flap_rate, N), f(out.mbc, N), f(out.mbc_rate, N)),
            (f(out.sas, 4), f(out.vibration, 4), f(out.vib_flags, 3), f(out.vib_fade), sw,
             f(out.vib_filters, 2)),
            (f(out.truth_samples, 8, 6), f(out.truth_mean, 6), f(out.truth_velocity, 6),
             f(out.applied, 4), f(out.applied_flags, 3)))


class CompiledLoop:
    """The compiled loop over built cores, writing into ``out``'s rows (if ``record``).

    Parameters
    ----------
    core, sas, ctrl
        The cores :func:`rsra_tools.runs.inproc.build_cores` built (``unsupported`` '').
    out : rsra_tools.runs.inproc.RunArrays
        The rows it fills.
    record : bool
        Whether to write the rows.
    pns : int
        The step period [ns] (control time ``k * pns * 1e-9``, as the Python loop).
    n : int
        The steps the run will take (the azimuth filters' matrices are tabled for them).
    """

    def __init__(self, core, sas, ctrl, out, record: bool, pns: int, n: int):
        self.core, self.sas, self.ctrl = core, sas, ctrl
        self._fst = np.array([sas.p_f if sas is not None else 0.0,
                              ctrl.supervisor.fade if ctrl is not None else 0.0,
                              -math.inf if ctrl is None else
                              min(ctrl.supervisor._last_valid.values())])
        self._ist = np.array([0, int(ctrl.supervisor._was_active) if ctrl else 0,
                              int(ctrl.law.filters.primed) if ctrl else 0], dtype=np.int64)
        self._A = _accel_pack(core)
        from rsra_sim.plant import LinearPlant
        self._linear = isinstance(core.plant, LinearPlant)
        self._args = (_plant_pack(core) if self._linear else _be_pack(core), _sensor_pack(core), self._A, _sas_pack(sas),
                      _ctrl_pack(ctrl, core, n), _act_pack(core), _rows_pack(out, record), bool(record),
                      sas is not None, ctrl is not None, self._fst, self._ist,
                      int(pns))

    def run(self, k0: int, k1: int) -> tuple[int, int]:
        """Run steps ``k0 .. k1 - 1`` compiled, then sync the cores' Python-side state.

        Parameters
        ----------
        k0, k1 : int
            First step and end (exclusive).

        Returns
        -------
        (int, int)
            ``(next step, status)``: status 1 = the guard tripped at the returned step (the core
            is left as ``SimulatorCore.apply`` leaves it before raising; ``core.k`` is one past
            it); 0 = all ran.
        """
        a = self._args
        k, status = (run_steps if self._linear else run_steps_be)(k0, k1, *a)
        core = self.core
        core.k = k + status
        core.plant._k = k + status
        self._sync()
        return int(k), int(status)

    def _sync(self) -> None:
        """The Python-side scalars the compiled loop kept in arrays, back into the cores."""
        self.core.accelerometer._head = int(self._A[10][0])
        if self.sas is not None:
            self.sas.p_f = float(self._fst[0])
        if self.ctrl is not None:
            self.ctrl.supervisor.fade = float(self._fst[1])
            self.ctrl.supervisor._was_active = bool(self._ist[1])
            self.ctrl.law.filters.primed = bool(self._ist[2])

