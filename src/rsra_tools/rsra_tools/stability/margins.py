"""Damping and disk margins of the discrete loop a run flies (pure: no rclpy).

The loop is :func:`rsra_tools.stability.closed_loop.closed_loop`'s: plant + SAS + vibration
controller at the step rate, with the sensor delay line and the command path (the real-time
pipeline, a link's latency), as the run executes it. Its state-space pieces:
``s_{k+1} = A s_k + B w_k`` with ``w`` added to the swashplate command at the plant input, and
``u_k = C s_k`` the command the plant is given. Broken there, the input sensitivity is

    S(z) = I + C (z I - A)^-1 B         (w -> the plant input, every loop closed)

the loop transfer ``L = S^-1 - I`` in the negative-feedback convention of the disk margin.

Disk margin (Seiler, Packard & Gahinet, "An Introduction to Disk Margins", IEEE CSM 2020),
balanced (skew sigma = 0): the loop stays stable for every multiplicative factor
``f = (1 + delta/2) / (1 - delta/2)``, ``|delta| < alpha``, in each channel at once, where

    alpha = 1 / max_w mu_Delta(S(e^{j w dt}) - I/2)      (Delta complex diagonal)

``mu`` is bounded above by python-control's :func:`control.disk_margins` (SLICOT AB13MD,
through slycot; a lower bound on alpha, i.e. a guaranteed margin) and by the plain largest
singular value (``sigma_max >= mu``: a smaller, still guaranteed alpha, the unstructured
bound). One channel at a time (the others closed), ``alpha_i = 1 / max_w |S_ii - 1/2|``.
A disk of size ``alpha`` is the gain range ``(2 -+ alpha) / (2 +- alpha)`` and the phase
``+-2 atan(alpha / 2)``.

The damping: ``s = log(lambda) / dt`` of the closed-loop eigenvalues, ``zeta = -Re s / |s|``,
over the oscillatory modes, ``|Im s| > MODE_MIN_IMAG`` (1 rad/s: the slow airframe modes
below it are the SAS's business, and a real root has no damping ratio).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MODE_MIN_IMAG", "Mode", "oscillatory_zeta", "least_damped_mode", "frequency_grid",
           "input_sensitivity", "DiskMargin", "disk_margin", "disk_to_gain_phase",
           "loop_transfer_ss", "loop_at_a_time"]

#: Modes with |Im s| above this [rad/s] count for the damping (continuous-equivalent s).
MODE_MIN_IMAG = 1.0


@dataclass
class Mode:
    """A closed-loop mode: ``s`` [1/s] (Im >= 0), ``zeta``, ``freq_hz`` (Im s / 2 pi) and
    ``dominant``: the states with the largest participation factors, ``[(name, share)]``."""

    s: complex
    zeta: float
    freq_hz: float
    dominant: list

    def describe(self) -> str:
        """One line: s [1/s], frequency [Hz], zeta and the three dominant states."""
        dom = ", ".join(f"{n} {w:.0%}" for n, w in self.dominant[:3])
        return (f"s = {self.s.real:+.4f} {self.s.imag:+.3f}j 1/s ({self.freq_hz:.3f} Hz), "
                f"zeta {self.zeta:.4f} ({self.zeta:.2%}); dominant: {dom}")

    def to_dict(self) -> dict:
        """The mode as a JSON-able dict (``s`` as ``[re, im]``)."""
        return {"s": [float(self.s.real), float(self.s.imag)], "zeta": float(self.zeta),
                "freq_hz": float(self.freq_hz),
                "dominant": [[n, float(w)] for n, w in self.dominant]}


def _s_plane(cl) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(np.asarray(cl.eigenvalues, complex)) * cl.rate_hz


def oscillatory_zeta(cl, min_imag: float = MODE_MIN_IMAG) -> tuple[float, int]:
    """The least damping ratio over the oscillatory modes of ``cl``, and its eigenvalue's index.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop (its ``eigenvalues`` and ``rate_hz``).
    min_imag : float
        Modes count with ``|Im s| > min_imag`` [rad/s], ``s = log(lambda) * rate_hz``.

    Returns
    -------
    zeta_min : float
        ``-Re s / |s|`` of the least damped such mode; ``inf`` if none.
    index : int
        That eigenvalue's index in ``cl.eigenvalues``; -1 if none.
    """
    s = _s_plane(cl)
    ok = np.isfinite(s) & (np.abs(s.imag) > min_imag)
    if not ok.any():
        return math.inf, -1
    zeta = np.full(s.shape, np.inf)
    zeta[ok] = -s.real[ok] / np.abs(s[ok])
    i = int(np.argmin(zeta))
    return float(zeta[i]), i


def _participation(cl, index: int, n: int = 4) -> list:
    """The ``n`` states of largest participation ``|w_k v_k| / sum`` in eigenvalue ``index``
    (right and left eigenvectors of A_cl: unit-free)."""
    from scipy.linalg import eig
    lam = cl.eigenvalues[index]
    ev, WL, VR = eig(cl.matrix, left=True, right=True)
    j = int(np.argmin(np.abs(ev - lam)))
    p = np.abs(np.conj(WL[:, j]) * VR[:, j])
    p = p / max(p.sum(), 1e-300)
    order = np.argsort(-p)[:n]
    names = cl.state_names or [f"s{i}" for i in range(len(p))]
    return [(names[k], float(p[k])) for k in order]


def least_damped_mode(cl, min_imag: float = MODE_MIN_IMAG) -> Mode | None:
    """The least damped oscillatory mode of ``cl`` (None if the loop has none).

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop; with ``cl.matrix`` the dominant states are found (participation
        factors), without it ``dominant`` is empty.
    min_imag : float
        Modes count with ``|Im s| > min_imag`` [rad/s].

    Returns
    -------
    Mode or None
        The mode, ``s`` with Im >= 0.
    """
    zeta, i = oscillatory_zeta(cl, min_imag)
    if i < 0:
        return None
    s = complex(_s_plane(cl)[i])
    if s.imag < 0:
        s = s.conjugate()
    dom = _participation(cl, i) if cl.matrix is not None else []
    return Mode(s=s, zeta=zeta, freq_hz=s.imag / (2 * math.pi), dominant=dom)


def frequency_grid(cl, n: int = 1500, w_min: float = 0.05) -> np.ndarray:
    """Frequencies at which the disk margins are evaluated.

    Log-spaced from ``w_min`` to just below Nyquist, plus a dense patch (+-6 |Re s|) around
    every lightly damped (zeta < 0.3) closed-loop mode, where S peaks sharply.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop (``rate_hz``, ``eigenvalues``).
    n : int
        Number of log-spaced points.
    w_min : float
        Lowest frequency [rad/s], > 0.

    Returns
    -------
    ndarray, shape (k,)
        Sorted unique frequencies [rad/s] in ``(0, pi rate_hz)``.
    """
    nyq = math.pi * cl.rate_hz
    w = np.geomspace(w_min, 0.999 * nyq, n)
    s = _s_plane(cl)
    s = s[np.isfinite(s) & (s.imag > w_min)]
    patches = [si.imag + max(abs(si.real), 1e-4) * np.linspace(-6, 6, 49)
               for si in s if -si.real / abs(si) < 0.3]
    if patches:
        w = np.concatenate([w] + patches)
    return np.unique(w[(w > 0) & (w < nyq)])


def input_sensitivity(cl, w: np.ndarray) -> np.ndarray:
    """Input sensitivity ``S = I + C (zI - A)^-1 B`` (``z = e^{j w dt}``) at the plant input.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop: ``matrix`` A (n, n), ``input_matrix`` B (n, m), ``output_matrix``
        C (m, n), ``rate_hz``.
    w : ndarray, shape (k,)
        Frequencies [rad/s].

    Returns
    -------
    ndarray, shape (k, m, m), complex

    Raises
    ------
    numpy.linalg.LinAlgError
        A not diagonalisable (singular eigenvector matrix).
    """
    A, B, C = cl.matrix, cl.input_matrix, cl.output_matrix
    lam, V = np.linalg.eig(A)
    CV = C @ V
    ViB = np.linalg.solve(V, B)
    z = np.exp(1j * np.asarray(w) / cl.rate_hz)
    # modal form: C (zI - A)^-1 B = sum_k CV[:, k] ViB[k, :] / (z - lam_k)
    H = np.einsum("ik,fk,kj->fij", CV, 1.0 / (z[:, None] - lam[None, :]), ViB)
    return np.eye(B.shape[1])[None] + H


def disk_to_gain_phase(alpha: float) -> tuple[float, float]:
    """Gain and phase margins of a balanced disk of size ``alpha``.

    Parameters
    ----------
    alpha : float
        Disk size, >= 0.

    Returns
    -------
    gain_db : float
        ``20 log10((2 + alpha) / (2 - alpha))`` [dB]; ``inf`` for ``alpha >= 2`` (or NaN).
    phase_deg : float
        ``2 atan(alpha / 2)`` [deg].
    """
    if not alpha < 2.0:
        return math.inf, 2.0 * math.degrees(math.atan(alpha / 2.0))
    return (20.0 * math.log10((2.0 + alpha) / (2.0 - alpha)),
            2.0 * math.degrees(math.atan(alpha / 2.0)))


@dataclass
class DiskMargin:
    """A disk margin: ``alpha`` and its gain [dB] and phase [deg], at ``freq_rad_s``;
    ``method`` says which bound on mu gave it."""

    alpha: float
    gain_db: float
    phase_deg: float
    freq_rad_s: float
    method: str

    def to_dict(self) -> dict:
        """The margin as a JSON-able dict (non-finite values as ``None``)."""
        return {"alpha": _f(self.alpha), "gain_db": _f(self.gain_db),
                "phase_deg": _f(self.phase_deg), "freq_rad_s": _f(self.freq_rad_s),
                "method": self.method}


def _f(x: float):
    return float(x) if math.isfinite(x) else None


def _margin(alpha_w: np.ndarray, w: np.ndarray, method: str) -> DiskMargin:
    i = int(np.argmin(alpha_w))
    g, p = disk_to_gain_phase(float(alpha_w[i]))
    return DiskMargin(float(alpha_w[i]), g, p, float(w[i]), method)


def loop_transfer_ss(cl):
    """``L`` as a discrete :class:`control.StateSpace` (negative feedback: ``S = (I + L)^-1``).

    Broken at the plant input the loop's own dynamics are ``A - B C`` and it returns
    ``u = C s``; the loop is closed by ``w = u``, so ``L = -C (zI - (A - B C))^-1 B``.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop (``matrix``, ``input_matrix``, ``output_matrix``, ``rate_hz``).

    Returns
    -------
    control.StateSpace
        Discrete, sample time ``1 / rate_hz`` [s].
    """
    import control
    A, B, C = cl.matrix, cl.input_matrix, cl.output_matrix
    return control.ss(A - B @ C, B, -C, np.zeros((C.shape[0], B.shape[1])), 1.0 / cl.rate_hz)


def disk_margin(cl, w: np.ndarray | None = None, *, mu: bool = True) -> dict:
    """Multi-loop (every channel at once) and loop-at-a-time disk margins of ``cl``.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop (see :func:`input_sensitivity`).
    w : ndarray, optional
        Frequencies [rad/s]; default :func:`frequency_grid`.
    mu : bool
        Bound mu by SLICOT AB13MD (slycot); ``False`` skips it (the singular-value bound
        only, for speed) and the multi-loop entry is then that bound.

    Returns
    -------
    dict
        ``{"multiloop": DiskMargin, "multiloop_sigma": DiskMargin, "per_loop": [DiskMargin
        per channel], "w": w, "alpha_w": multi-loop alpha(w), "alpha_sigma_w",
        "alpha_loop_w": (m, len(w))}``.

    Raises
    ------
    numpy.linalg.LinAlgError
        As :func:`input_sensitivity`.
    """
    if w is None:
        w = frequency_grid(cl)
    S = input_sensitivity(cl, w)
    m = S.shape[1]
    M = S - 0.5 * np.eye(m)[None]
    sig = np.linalg.svd(M, compute_uv=False)[:, 0]
    alpha_sigma = 1.0 / sig
    alpha_loop = 1.0 / np.abs(np.diagonal(M, axis1=1, axis2=2)).T
    out = {"w": w, "alpha_sigma_w": alpha_sigma, "alpha_loop_w": alpha_loop,
           "multiloop_sigma": _margin(alpha_sigma, w, "sigma_max bound (unstructured)"),
           "per_loop": [_margin(alpha_loop[i], w, "SISO |S_ii - 1/2|") for i in range(m)]}
    if mu:
        alpha_mu = _mu_alpha(M)
        out["alpha_w"] = alpha_mu
        out["multiloop"] = _margin(alpha_mu, w, "mu upper bound (control.disk_margins "
                                                "method: SLICOT AB13MD)")
    else:
        out["alpha_w"] = alpha_sigma
        out["multiloop"] = out["multiloop_sigma"]
    return out


def _mu_alpha(M: np.ndarray) -> np.ndarray:
    """``1 / mu_upper(M(w))`` per frequency, complex scalar blocks, by AB13MD (the routine
    :func:`control.disk_margins` calls; called here on the sensitivity evaluated above)."""
    from slycot import ab13md
    m = M.shape[1]
    nblock = np.ones(m, dtype=int)
    itype = 2 * np.ones(m, dtype=int)
    return np.array([1.0 / ab13md(Mi, nblock, itype)[0] for Mi in M])


def loop_at_a_time(cl, w: np.ndarray | None = None) -> list:
    """Per channel: the SISO disk margin with the other channels closed.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop.
    w : ndarray, optional
        Frequencies [rad/s]; default :func:`frequency_grid`.

    Returns
    -------
    list of DiskMargin
        One per plant input channel.
    """
    return disk_margin(cl, w, mu=False)["per_loop"]
