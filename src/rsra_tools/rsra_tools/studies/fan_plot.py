"""The blade's fan plot: rotating flap and lag frequencies against rotor speed.

Solves the rotating-beam modes (:mod:`rsra_sim.blade_element.beam_modes`) of the plant's blade
(:func:`rsra_sim.blade_element.blade_structure.blade_beams`) from 0 to
``fan_plot.omega_fraction_max`` of the nominal rotor speed, checks every point against the
independent Rayleigh-Ritz solve (:mod:`rsra_sim.blade_element.beam_ritz`), and draws the
frequencies [per rev of the nominal speed, and Hz] with the 1..6/rev lines.
``python -m rsra_tools.studies.fan_plot`` (or ``rsra modes``) writes docs/figures/fan_plot.png
and prints the table at 100 % speed.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["FanPlot", "fan_plot", "table_markdown", "draw", "main"]


@dataclass(frozen=True)
class FanPlot:
    """Frequencies over rotor speed.

    Attributes
    ----------
    omega_nominal : float                 nominal rotor speed [rad/s]
    omega : ndarray (p,)                  rotor speeds [rad/s]
    flap_rad_s, lag_rad_s : ndarray (p, k) FE frequencies [rad/s]
    flap_ritz, lag_ritz : ndarray (p, k)   Rayleigh-Ritz frequencies [rad/s]
    southwell_flap, southwell_lag : ndarray (k,)  ``(omega^2 - omega_0^2) / Omega^2`` at nominal
    """

    omega_nominal: float
    omega: np.ndarray
    flap_rad_s: np.ndarray
    lag_rad_s: np.ndarray
    flap_ritz: np.ndarray
    lag_ritz: np.ndarray
    southwell_flap: np.ndarray
    southwell_lag: np.ndarray

    def worst_disagreement(self) -> float:
        """Largest |FE - Ritz| / max(FE, 0.05 Omega_nominal) over every mode and speed."""
        fe = np.concatenate([self.flap_rad_s, self.lag_rad_s], axis=1)
        rr = np.concatenate([self.flap_ritz, self.lag_ritz], axis=1)
        return float(np.max(np.abs(fe - rr) / np.maximum(fe, 0.05 * self.omega_nominal)))


def fan_plot(blade_file: str | None = None, structure_file: str | None = None,
             model_omega: float | None = None) -> FanPlot:
    """Solve the fan plot of the shipped (or given) blade, FE and Rayleigh-Ritz.

    Parameters
    ----------
    blade_file : str, optional
        Blade-element parameter file; default the shipped ``blade_element.yaml``.
    structure_file : str, optional
        Blade structure file; default the shipped ``blade_structure.yaml``.
    model_omega : float, optional
        Rotor speed [rad/s] used when the file's ``rotor.omega_rad_s`` is 0; default the
        shipped model file's.

    Returns
    -------
    FanPlot
        Frequencies at ``fan_points`` speeds from 0 to ``fan_fraction_max`` of nominal.

    Raises
    ------
    rsra_common.config.ConfigError
        A file that cannot be read or fails validation.
    """
    from rsra_sim.blade_element.beam_modes import solve_modes
    from rsra_sim.blade_element.beam_ritz import ritz_frequencies
    from rsra_sim.blade_element.blade_structure import blade_beams, load_blade_structure
    from rsra_sim.blade_element.params import load_blade_element_params
    params = load_blade_element_params(blade_file, model_omega=model_omega)
    st = load_blade_structure(structure_file)
    flap, lag = blade_beams(params, st)
    om = np.linspace(0.0, st.fan_fraction_max, st.fan_points) * params.omega
    out = {}
    for name, beam, n in (("flap", flap, st.n_flap_modes), ("lag", lag, st.n_lag_modes)):
        out[name] = np.array([solve_modes(beam, w, n, st.n_elements).frequency_rad_s
                              for w in om])
        out[name + "_ritz"] = np.array([ritz_frequencies(beam, w, n) for w in om])
        w0 = solve_modes(beam, 0.0, n, st.n_elements).frequency_rad_s
        wn = solve_modes(beam, params.omega, n, st.n_elements).frequency_rad_s
        out[name + "_sw"] = (wn ** 2 - w0 ** 2) / params.omega ** 2
    return FanPlot(omega_nominal=params.omega, omega=om, flap_rad_s=out["flap"],
                   lag_rad_s=out["lag"], flap_ritz=out["flap_ritz"], lag_ritz=out["lag_ritz"],
                   southwell_flap=out["flap_sw"], southwell_lag=out["lag_sw"])


def _nominal_row(fan: FanPlot) -> int:
    return int(np.argmin(np.abs(fan.omega - fan.omega_nominal)))


def table_markdown(fan: FanPlot) -> str:
    """The modes at 100 % speed: per rev, Hz, non-rotating Hz, Southwell K, Ritz difference.

    Parameters
    ----------
    fan : FanPlot
        A result of :func:`fan_plot`.

    Returns
    -------
    str
        A Markdown table, one row per mode (no trailing newline).
    """
    i = _nominal_row(fan)
    lines = ["| mode | per rev | Hz | non-rotating Hz | Southwell K | FE - Ritz |",
             "|---|---:|---:|---:|---:|---:|"]
    for kind, fe, rr, sw in (("flap", fan.flap_rad_s, fan.flap_ritz, fan.southwell_flap),
                             ("lag", fan.lag_rad_s, fan.lag_ritz, fan.southwell_lag)):
        for k in range(fe.shape[1]):
            label = f"{kind} {'rigid' if k == 0 else f'elastic {k}'}"
            d = (fe[i, k] - rr[i, k]) / fe[i, k]
            lines.append(f"| {label} | {fe[i, k] / fan.omega_nominal:.3f} | "
                         f"{fe[i, k] / (2 * np.pi):.2f} | {fe[0, k] / (2 * np.pi):.2f} | "
                         f"{sw[k]:.3f} | {100 * d:+.3f} % |")
    return "\n".join(lines)


def draw(fan: FanPlot, path: str | Path) -> None:
    """Write the fan plot PNG (per rev of the nominal speed on the left axis, Hz on the right).

    Parameters
    ----------
    fan : FanPlot
        A result of :func:`fan_plot`.
    path : str or Path
        The PNG written (its directory must exist).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    frac = fan.omega / fan.omega_nominal
    fig, ax = plt.subplots(figsize=(7.5, 6.0))
    for n in range(1, 7):
        ax.plot(frac * 100, n * frac, color="0.75", lw=0.8, ls="--")
        ax.text(frac[-1] * 100 + 0.5, n * frac[-1], f"{n}/rev", fontsize=8, color="0.4",
                va="center")
    for k in range(fan.flap_rad_s.shape[1]):
        ax.plot(frac * 100, fan.flap_rad_s[:, k] / fan.omega_nominal, "b-",
                label="flap (FE)" if k == 0 else None)
        ax.plot(frac * 100, fan.flap_ritz[:, k] / fan.omega_nominal, "b.", ms=3,
                label="flap (Rayleigh-Ritz)" if k == 0 else None)
    for k in range(fan.lag_rad_s.shape[1]):
        ax.plot(frac * 100, fan.lag_rad_s[:, k] / fan.omega_nominal, "r-",
                label="lag (FE)" if k == 0 else None)
        ax.plot(frac * 100, fan.lag_ritz[:, k] / fan.omega_nominal, "r.", ms=3,
                label="lag (Rayleigh-Ritz)" if k == 0 else None)
    ax.axvline(100.0, color="k", lw=0.6)
    ax.set_xlim(0, frac[-1] * 100 + 6)
    ax.set_ylim(0, 8)
    ax.set_xlabel("rotor speed [% of nominal]")
    ax.set_ylabel("frequency [per rev of the nominal speed]")
    def to_hz(y: ArrayLike) -> np.ndarray:
        return np.asarray(y) * fan.omega_nominal / (2 * np.pi)

    def to_per_rev(f: ArrayLike) -> np.ndarray:
        return np.asarray(f) * 2 * np.pi / fan.omega_nominal

    hz = ax.secondary_yaxis("right", functions=(to_hz, to_per_rev))
    hz.set_ylabel("frequency [Hz]")
    ax.set_title("S-61-class blade (class EI, the plant's mass and hinge): rotating modes",
                 fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(out: str = "docs/figures/fan_plot.png") -> FanPlot:
    """Command line: draw the shipped blade's fan plot and print its table.

    Parameters
    ----------
    out : str
        The PNG written (parent directories made).

    Returns
    -------
    FanPlot
        The fan plot drawn.
    """
    fan = fan_plot()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    draw(fan, out)
    print(table_markdown(fan))
    print(f"worst FE / Rayleigh-Ritz disagreement over the plot: "
          f"{100 * fan.worst_disagreement():.3f} %")
    print(f"wrote {out}")
    return fan


if __name__ == "__main__":
    main()
