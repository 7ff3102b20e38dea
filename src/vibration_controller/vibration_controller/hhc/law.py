"""The HHC law: window, update on the applied harmonics, N/rev synthesis (pure numpy).

Per control step :meth:`HhcLaw.step` takes the accelerations and the (checked) blade-1
azimuth and returns the N/rev command; the supervisor then fades and limits it, and
:meth:`HhcLaw.applied` hands back what the plant really received. Both streams are
demodulated over the same whole revolutions, so the update and the online identification use
the APPLIED harmonics ``u_m`` (after fade, rate limit and authority clip), not the commanded
ones: under saturation the Newton step restarts from what was flown (no wind-up) and the RLS
pairs each measured ``z`` with the input that caused it.

After an update ``settle_revs`` whole revolutions (default 1) are skipped before the next
window, so that the quasi-static ``z = z0 + T u`` the update assumes holds when measuring.
"""
from __future__ import annotations

import math

import numpy as np

from rsra_common.interfaces import ACCEL_FIELDS

from .demod import Demodulator
from .rls import RlsIdentifier
from .settings import HhcSettings
from .tfile import TMatrix
from .update import ConvergenceCheck, check_convergence, rate_weight, update_matrices, weights

__all__ = ["HhcLaw"]

_TWO_PI = 2.0 * math.pi


class HhcLaw:
    """Demodulation, T-matrix update and N/rev synthesis; one :meth:`step` per control period.

    Parameters
    ----------
    settings : HhcSettings
    tm : TMatrix
        The model T (offline), or the initial T (online).
    control_names : tuple of str
        Full control vector order (the swashplate command).
    harmonic : int
        N.
    T_ref : ndarray (2n, 2m), optional
        An independent T of the plant (the model's own, or one identified on the run's plant)
        the convergence is checked against before the run (design time), named
        ``reference``. Online estimates are re-checked against the last accepted T, never
        this one, unless ``check.online: oracle`` (a study).

    Attributes
    ----------
    check : ConvergenceCheck      the start-up check
    warnings : list of str        what the check found short of a refusal
    recheck_rejections : int      RLS estimates whose gains failed the re-check (not adopted)
    T_accepted : ndarray          the T whose gains are flying

    Raises
    ------
    ValueError
        If the update does not converge with the configured T against itself, or (with
        ``check.on_fail: refuse``) against the reference T; the reason names the radius.
    """

    def __init__(self, settings: HhcSettings, tm: TMatrix, control_names, harmonic: int,
                 T_ref: np.ndarray | None = None, reference: str = "none"):
        s = self.settings = settings
        self.N = int(harmonic)
        self.control_names = tuple(control_names)
        self._out_idx = np.array([self.control_names.index(c) for c in s.outputs])
        self._ch_idx = np.array([ACCEL_FIELDS.index(c) for c in s.channels])
        self.m = len(s.outputs)
        self.nz = 2 * len(s.channels)
        self.Wz, self.Wu = weights(s, self.m)
        self.Wdu = rate_weight(s, self.m)
        self.T0 = np.array(tm.T, float)
        self.z0_init = np.array(tm.z0, float)
        self.T_ref = None if T_ref is None else np.array(T_ref, float)
        self.reference = reference
        self.warnings: list[str] = []
        try:
            self.K, self.L = update_matrices(self.T0, self.Wz, self.Wu, s.alpha, self.Wdu)
            self.check = check_convergence(
                self.T0, self.Wz, self.Wu, s.alpha, self.Wdu, T_ref=self.T_ref,
                reference=reference, T_se=tm.T_se, k_se=s.check_uncertainty_se,
                draws=s.check_draws, seed=s.seed)
        except np.linalg.LinAlgError as exc:
            raise ValueError(f"hhc: {exc}") from None
        self._judge(self.check)
        self.radius = self.check.radius_self
        self.demod = Demodulator(len(s.channels), self.N)
        self.demod_u = Demodulator(self.m, self.N)   # the applied harmonics, same windows
        self.u = np.zeros(2 * self.m)          # harmonic amplitudes [u_c..., u_s...] [rad]
        self.z = np.zeros(self.nz)             # last measured harmonics
        self.u_measured = np.zeros(2 * self.m)  # harmonics applied during the last window
        self._a = np.zeros(len(s.channels))
        self._ua = np.zeros(self.m)
        self._out = np.zeros(len(self.control_names))
        self._rng = np.random.Generator(np.random.PCG64(s.seed))
        self.recheck_rejections = 0
        self.last_recheck: float | None = None
        #: the T whose gains fly (the file's, then each accepted online estimate)
        self.T_accepted = self.T0.copy()
        self.rls: RlsIdentifier | None = None
        if s.identification == "online":
            self.rls = RlsIdentifier(self.T0, self.z0_init, s.forgetting, s.prior_u_rad)
        self.reset()

    def _judge(self, c: ConvergenceCheck) -> None:
        s = self.settings
        if not c.radius_self < 1.0:
            raise ValueError(f"hhc: the update does not converge with the configured T: "
                             f"rho(I - K T - alpha D^-1 W_u) = {c.radius_self:.4g} >= 1 "
                             f"(alpha = {s.alpha:g})")
        if c.radius_reference is not None and not c.radius_reference < 1.0:
            msg = (f"hhc: the update with the configured T does not converge on the "
                   f"{c.reference} T: rho(I - K T_ref - L) = {c.radius_reference:.4g} >= 1 "
                   f"(alpha = {s.alpha:g}; own-T rho {c.radius_self:.3g})")
            if s.check_on_fail == "refuse":
                raise ValueError(msg + "; set hhc.check.on_fail: warn to fly it anyway")
            self.warnings.append(msg)
        if c.radius_perturbed is not None and not c.radius_perturbed < 1.0:
            self.warnings.append(
                f"hhc: within its stated uncertainty the configured T may not converge: "
                f"worst rho(I - K (T + {c.k_se:g} se E) - L) = {c.radius_perturbed:.4g} >= 1 "
                f"over {c.draws} corners")

    @property
    def T(self) -> np.ndarray:
        """The T in use (the online estimate, or the fixed one)."""
        return self.rls.T if self.rls is not None else self.T0

    def reset(self) -> None:
        """Zero the harmonics and forget the current window (switch-on / resume)."""
        self.u[:] = 0.0
        self.demod.reset()
        self.demod_u.clear()
        self._in_window = False  # the first wrap after a reset opens the first window
        self._stale_sample = False
        self._sampled = False    # this step's sample went into the window
        self._revs = 0           # whole revolutions in the current window
        self._skip = 0           # revolutions still to skip (settling after an update)
        self._dither = np.zeros(2 * self.m)
        self.updates = 0

    def _clear_windows(self) -> None:
        self.demod.clear()
        self.demod_u.clear()

    @property
    def recheck_against(self) -> str:
        """What the online re-check judges an estimate on (named in the node's outputs)."""
        if self.settings.check_online == "oracle" and self.T_ref is not None:
            return f"oracle: the {self.reference} T (a plant-derived reference, not flight data)"
        return "the last accepted T (the flight computer's own)"

    def _recheck(self, T_new: np.ndarray) -> None:
        """Adopt the gains of an RLS estimate only if they converge on the T checked against.

        That T is the last accepted one (whose gains are flying): what the flight computer
        has. Only ``check.online: oracle`` (a study) checks on the plant-derived reference.
        """
        s = self.settings
        try:
            K, L = update_matrices(T_new, self.Wz, self.Wu, s.alpha, self.Wdu)
        except np.linalg.LinAlgError:
            self.recheck_rejections += 1
            return      # keep the last good gains until the estimate is well conditioned
        oracle = s.check_online == "oracle" and self.T_ref is not None
        T_chk = self.T_ref if oracle else self.T_accepted
        A = np.eye(K.shape[0]) - K @ T_chk - L
        self.last_recheck = float(np.max(np.abs(np.linalg.eigvals(A))))
        if not self.last_recheck < 1.0:
            self.recheck_rejections += 1
            return
        self.K, self.L = K, L
        self.T_accepted = np.array(T_new, float)

    def _update(self, z: np.ndarray) -> None:
        s = self.settings
        self.z[:] = z
        um = self.u_measured
        if self.demod_u.n > 0:
            um[:] = self.demod_u.solve()
        else:   # stepped without a supervisor: what was commanded was flown
            np.add(self.u, self._dither, out=um)
        if self.rls is not None:
            self.rls.update(um, z)
            self._recheck(self.rls.T)
        # Newton step from the point measured: u+ = u_m - alpha D^-1 (T'W_z z + W_u u_m)
        self.u[:] = um - self.K @ z - self.L @ um
        self.updates += 1
        if s.dither_rad > 0.0 and self.rls is not None and (
                s.dither_updates == 0 or self.updates < s.dither_updates):
            self._dither = s.dither_rad * self._rng.choice((-1.0, 1.0), size=2 * self.m)
        else:
            self._dither[:] = 0.0

    def step(self, accel: np.ndarray, azimuth: float) -> np.ndarray:
        """One control step: demodulate, update once per ``update_every_revs``, synthesise.

        Parameters
        ----------
        accel : ndarray, shape (6,)
            The sensed accelerations in ``ACCEL_FIELDS`` order.
        azimuth : float
            Blade-1 azimuth [rad], checked by the caller (increments forward and near
            ``Omega T``).

        Returns
        -------
        ndarray, shape (n_controls,)
            The swashplate increments in the full control order [rad]; the same array is
            reused by the next call.
        """
        s = self.settings
        psi = azimuth % _TWO_PI
        d = self.demod
        if d.wrapped(psi):
            if not self._in_window:
                self._in_window = True
                self._clear_windows()
            elif self._skip > 0:
                self._skip -= 1
                self._clear_windows()
            else:
                self._revs += 1
                if self._revs >= s.update_every_revs:
                    self._update(d.solve())
                    self._revs = 0
                    self._skip = s.settle_revs
                    self._clear_windows()
                    # This step's sample still reflects the harmonics before the update
                    # (the accelerations of step k answer the command of step k - 1).
                    self._stale_sample = True
        self._sampled = self._in_window and self._skip == 0 and not self._stale_sample
        if self._sampled:
            np.take(accel, self._ch_idx, out=self._a)
            d.accumulate(self._a, psi)
        self._stale_sample = False
        self._psi = psi
        x = self.N * psi
        c, sn = math.cos(x), math.sin(x)
        ua = self.u + self._dither
        out = self._out
        out[self._out_idx] = ua[:self.m] * c + ua[self.m:] * sn
        return out

    def applied(self, u: np.ndarray) -> None:
        """Record what the plant received this step (its harmonics are what T is fitted to).

        Parameters
        ----------
        u : ndarray, shape (n_controls,)
            The applied increments in the full control order, after fade and limits [rad].
        """
        if self._sampled:
            np.take(u, self._out_idx, out=self._ua)
            self.demod_u.accumulate(self._ua, self._psi)
            self._sampled = False

    @property
    def states(self) -> np.ndarray:
        """Harmonics in use and the last measured ones: ``[u (2m), z (2n)]``."""
        return np.concatenate([self.u, self.z])

    def state_names(self) -> tuple:
        """Names of :attr:`states`: ``u_<output>_cos|sin`` then ``z_<channel>_cos|sin``."""
        s = self.settings
        return tuple([f"u_{c}_{p}" for p in ("cos", "sin") for c in s.outputs]
                     + [f"z_{c}_{p}" for p in ("cos", "sin") for c in s.channels])
