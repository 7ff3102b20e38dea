"""The off-harmonic judge's lines in the report (text only; the judging is in
:mod:`rsra_tools.analysis.off_harmonic`)."""
from __future__ import annotations

import math

__all__ = ["format_off_harmonic"]


def _display(ax: str, v: float) -> tuple[float, str]:
    angular = ax in ("p_dot", "q_dot", "r_dot")
    return (math.degrees(v), "deg/s^2") if angular else (v, "ft/s^2")


def format_off_harmonic(axes: dict, title: str = "Off-harmonic lines") -> list[str]:
    """The report's lines: per axis the largest off-harmonic line, then the FLAGGED verdicts.

    Parameters
    ----------
    axes : dict
        ``{axis: entry}``, each entry with an ``off_harmonic`` judged line
        (:func:`~rsra_tools.analysis.off_harmonic.window_off_harmonic`) or None.
    title : str
        The first line's title.

    Returns
    -------
    list of str
        Empty if no axis has a line.
    """
    rows = [(ax, e.get("off_harmonic")) for ax, e in axes.items()]
    if not any(oh for _, oh in rows):
        return []
    lines = [f"{title} (largest line outside N/rev and its leakage band; level: LS sinusoid, "
             "95 % Rice interval; growth: exponential envelope, 95 % interval)"]
    flags = []
    for ax, oh in rows:
        if not oh:
            continue
        lv, unit = _display(ax, oh["level"])
        lo, hi = (_display(ax, v)[0] for v in oh["level_ci95"])
        g0, g1 = oh["growth_ci95"]
        above = oh.get("above_n_rev_db")
        growth = ("growth not resolved (a transient)" if g0 is None or not math.isfinite(g0)
                  else f"growth {oh['growth_per_s']:+.3f} [{g0:+.3f}, {g1:+.3f}] 1/s")
        lines.append(f"  {ax:6} {oh['freq_hz']:7.2f} Hz  {lv:.3g} [{lo:.3g}, {hi:.3g}] {unit}"
                     f"  {growth}"
                     + ("" if above is None else f"  {above:+.0f} dB vs N/rev")
                     + ("" if oh["detected"] else "  (not above the noise)")
                     + ("  << FLAGGED" if oh.get("flagged") else ""))
        if oh.get("flagged"):
            flags.append(f"  FLAGGED {ax}: {oh['cause']}")
        elif oh.get("cause"):
            flags.append(f"  ({ax}, not a headline axis: {oh['cause']})")
    return lines + (flags or ["  no line flagged (none grows, none 20 dB above N/rev)"])
