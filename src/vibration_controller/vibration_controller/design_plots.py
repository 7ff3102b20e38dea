"""Figures of the design in the paper's style: Fig. 1 (penalty) and Fig. 3 (roots)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .design import DesignResult, filter_response

__all__ = ["plot_penalty", "plot_roots", "write_design_plots"]

_CASES = (("open_loop", "open loop", "o", "tab:blue"),
          ("closed_loop", "closed loop", "x", "tab:red"),
          ("no_rotor_feedback", "closed loop, no rotor-state feedback", "^", "tab:green"),
          ("no_fuselage_feedback", "closed loop, no fuselage feedback (SAS case)", "s", "tab:gray"))


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_penalty(result: DesignResult, path: Path) -> Path:
    """Fig. 1: magnitude and phase of the frequency-shaped penalty against ``omega / (h Omega)``.

    Parameters
    ----------
    result : DesignResult
        Gives the filter damping and the primary harmonic ``h``.
    path : Path
        PNG file to write.

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    ratio = np.logspace(-1, 1, 2001)
    zeta = result.aug.spec.filter_damping
    h = filter_response(ratio, zeta)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.5, 6), sharex=True)
    with np.errstate(divide="ignore"):
        ax1.semilogx(ratio, 20 * np.log10(np.abs(h)), color="k")
    ax1.set_ylabel("|H| [dB]  (penalty $|H|^2/a^2$)")
    ax1.set_ylim(-40, 40)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.set_title(f"Frequency-shaped penalty, filter at {result.aug.spec.harmonics[0]:g}$\\Omega$"
                  f" (zeta = {zeta:g})")
    ax2.semilogx(ratio, np.degrees(np.angle(h)), color="k")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel(r"frequency ratio $\omega / 5\Omega$")
    ax2.set_yticks([-90, -45, 0, 45, 90])
    ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_roots(result: DesignResult, path: Path) -> Path:
    """Fig. 3: fuselage, rotor and filter roots for the open- and closed-loop cases.

    Parameters
    ----------
    result : DesignResult
        Its ``roots`` must hold ``open_loop``, ``closed_loop``, ``no_rotor_feedback`` and
        ``no_fuselage_feedback``.
    path : Path
        PNG file to write.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    KeyError
        If a root case is missing from ``result.roots``.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    for ax, group, title in zip(axes, ("fuselage", "rotor", "filter"),
                                ("a) fuselage roots", "b) rotor roots", "c) filter roots")):
        for key, label, marker, color in _CASES:
            ev = result.roots[key].of(group)
            ev = ev[ev.imag >= -1e-9]
            if ev.size:
                filled = marker == "x"
                ax.scatter(ev.real, ev.imag, marker=marker, label=label, s=50,
                           c=color if filled else "none", edgecolors=None if filled else color)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_title(title)
        ax.set_xlabel(r"Re $\lambda$ [1/s]")
        ax.set_ylabel(r"Im $\lambda$ [rad/s]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_design_plots(result: DesignResult, directory: str | Path) -> list[Path]:
    """Write Fig. 1 and Fig. 3 (``fig1_penalty.png``, ``fig3_roots.png``) into ``directory``.

    Parameters
    ----------
    result : DesignResult
    directory : str or Path
        Created if missing.

    Returns
    -------
    list of Path
        The two files written.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    return [plot_penalty(result, d / "fig1_penalty.png"), plot_roots(result, d / "fig3_roots.png")]
