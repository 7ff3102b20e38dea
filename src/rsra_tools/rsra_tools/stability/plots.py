"""Figures of ``rsra margins``: disk margin against frequency, the perturbation tornado.

Matplotlib with the Agg backend, as :mod:`rsra_tools.analysis.report`; each function writes
one PNG and returns its path.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_disk_margin", "plot_tornado"]


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _gain_db(alpha: np.ndarray) -> np.ndarray:
    a = np.minimum(np.asarray(alpha, float), 1.999999)
    return 20.0 * np.log10((2.0 + a) / (2.0 - a))


def plot_disk_margin(dm: dict, path, title: str = "", channels=()) -> Path:
    """Plot the disk-based gain [dB] and phase [deg] margins against frequency [Hz].

    The multi-loop mu bound, the singular-value bound and each loop at a time.

    Parameters
    ----------
    dm : dict
        A result of :func:`rsra_tools.stability.margins.disk_margin` (``w``, ``alpha_w``,
        ``alpha_sigma_w``, ``alpha_loop_w``, ``multiloop``).
    path : str or path-like
        The PNG written (parent directories made).
    title : str
        Figure title; empty for the default.
    channels : sequence of str
        Channel names for the per-loop curves (``loop i`` past their end).

    Returns
    -------
    Path
        The path written.
    """
    plt = _plt()
    w = np.asarray(dm["w"])
    f = w / (2 * np.pi)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    curves = [("multi-loop (mu bound)", dm["alpha_w"], "k", 1.8),
              ("multi-loop (sigma_max bound)", dm["alpha_sigma_w"], "0.5", 1.0)]
    for i, a in enumerate(dm["alpha_loop_w"]):
        name = channels[i] if i < len(channels) else f"loop {i}"
        curves.append((f"{name} alone", a, f"C{i}", 0.9))
    for lab, a, c, lw in curves:
        a = np.asarray(a)
        axs[0].semilogx(f, _gain_db(a), color=c, lw=lw, label=lab)
        axs[1].semilogx(f, 2 * np.degrees(np.arctan(np.minimum(a, 1e3) / 2)), color=c, lw=lw)
    m = dm["multiloop"]
    axs[0].plot(m.freq_rad_s / (2 * np.pi), m.gain_db, "rv", ms=8,
                label=f"least: {m.gain_db:.2f} dB, {m.phase_deg:.1f} deg at "
                      f"{m.freq_rad_s / (2 * np.pi):.2f} Hz")
    axs[0].set_ylabel("disk gain margin [dB]")
    axs[0].set_ylim(0, 40)
    axs[1].set_ylabel("disk phase margin [deg]")
    axs[1].set_ylim(0, 90)
    axs[1].set_xlabel("frequency [Hz]")
    for ax in axs:
        ax.grid(True, which="both", alpha=0.3)
    axs[0].legend(fontsize=7, loc="lower right")
    axs[0].set_title(title or "disk margins at the plant input", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, plt, path)


def plot_tornado(rows: list[dict], path, title: str = "") -> Path:
    """Plot one bar per perturbation: the smallest destabilising change down and up.

    Each bar is a fraction of the search limit (a bar to the limit, hatched: none found).

    Parameters
    ----------
    rows : list of dict
        ``{"label", "down": Finding.to_dict(), "up": Finding.to_dict()}``.
    path : str or path-like
        The PNG written (parent directories made).
    title : str
        Figure title; empty for the default.

    Returns
    -------
    Path
        The path written.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 0.45 * len(rows) + 1.2))
    for i, r in enumerate(rows):
        for key, sign in (("down", -1), ("up", 1)):
            d = r[key]
            lim = abs(d["limit"]) or 1.0
            found = d["value"] is not None
            frac = abs(d["value"]) / lim if found else (1.0 if d["limit"] else 0.0)
            ax.barh(i, sign * frac, color="C3" if found else "0.8",
                    hatch="" if found else "//", edgecolor="k", lw=0.5)
            ax.text(sign * (frac + 0.02), i, d["text"], va="center",
                    ha="left" if sign > 0 else "right", fontsize=7)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([r["label"] for r in rows], fontsize=8)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlim(-1.6, 1.6)
    ax.set_xlabel("smallest destabilising change / search limit (red: found; grey: none "
                  "up to the limit)", fontsize=8)
    ax.invert_yaxis()
    ax.set_title(title or "perturbations that destabilise the loop", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, plt, path)


def save_figure(fig, plt, path) -> Path:
    """Write ``fig`` to ``path`` (PNG, 110 dpi; parent directories made), close it and
    return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
