"""Figures of an identification: input spectra and measured vs fitted derivatives."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_inputs", "plot_fit", "write_ident_plots"]


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_inputs(u: np.ndarray, dt: float, omega: float, names, path: Path) -> Path:
    """Plot the Welch PSD of each applied control [rad^2/Hz], the harmonics k Omega marked.

    Parameters
    ----------
    u : ndarray, shape (K, m)
        The applied controls [rad], one column per control.
    dt : float
        Sample interval [s].
    omega : float
        Rotor speed [rad/s].
    names : sequence of str
        The controls' names (legend), one per column.
    path : Path
        The PNG written (its directory must exist).

    Returns
    -------
    Path
        ``path``.
    """
    import scipy.signal
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    nper = min(len(u), int(round(8.0 / dt)))
    for j, n in enumerate(names):
        f, P = scipy.signal.welch(u[:, j] - u[:, j].mean(), fs=1 / dt, nperseg=nper)
        ax.semilogy(f, P, lw=0.8, label=n)
    f_rev = omega / (2 * np.pi)
    for k in range(1, 8):
        ax.axvline(k * f_rev, color="k", lw=0.5, ls=":")
    ax.set_xlim(0, 7.5 * f_rev)
    ax.set_ylim(1e-14, None)
    ax.set_xlabel("frequency [Hz]  (dotted: k Omega)")
    ax.set_ylabel("PSD of applied input [rad$^2$/Hz]")
    ax.set_title("Identification input (applied swashplate = SAS + excitation)")
    ax.legend(fontsize=8, ncol=4)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_fit(res, path: Path, rows=("w", "q", "p", "beta_1c_dot"), window_s: float = 1.0) -> Path:
    """Plot the measured and fitted derivative of a few rows over the last ``window_s`` seconds.

    Parameters
    ----------
    res : IdentResult
        With ``measured`` and ``fitted`` set.
    path : Path
        The PNG written (its directory must exist).
    rows : sequence of str
        State names of the rows drawn (those not in the model are skipped).
    window_s : float
        Length of the window shown [s].

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    rows = [r for r in rows if r in res.state_names]
    n = min(len(res.measured), int(round(window_s / res.dt)))
    t = np.arange(len(res.measured))[-n:] * res.dt
    fig, axes = plt.subplots(len(rows), 1, figsize=(7, 1.9 * len(rows)), sharex=True)
    for ax, r in zip(np.atleast_1d(axes), rows):
        i = res.state_names.index(r)
        ax.plot(t, res.measured[-n:, i], color="k", lw=1.0, label="measured")
        ax.plot(t, res.fitted[-n:, i], color="tab:red", lw=0.8, ls="--", label="fitted")
        fit = res.rows[i]
        ax.set_ylabel(f"{r}'", rotation=0, labelpad=25)
        ax.set_title(f"R$^2$ = {fit.r2:.6f}, residual rms {fit.residual_rms:.2g}", fontsize=8)
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    fig.suptitle(f"Fit ({res.method}): derivative vs model prediction", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_ident_plots(res, u: np.ndarray, omega: float, out_dir) -> list[Path]:
    """Write the figures ``ident_inputs.png`` and ``ident_fit.png`` into ``out_dir``.

    Parameters
    ----------
    res : IdentResult
        With ``measured`` and ``fitted`` set.
    u : ndarray, shape (K, m)
        The applied controls [rad].
    omega : float
        Rotor speed [rad/s].
    out_dir : str or path-like
        Directory (made if missing).

    Returns
    -------
    list of Path
        The two paths written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [plot_inputs(u, res.dt, omega, res.control_names, out / "ident_inputs.png"),
            plot_fit(res, out / "ident_fit.png")]
