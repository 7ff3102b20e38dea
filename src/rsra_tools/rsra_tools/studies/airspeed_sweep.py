"""Vibration against airspeed on the blade-element plant (pure: no rclpy).

For each airspeed V the plant is trimmed (starting from the previous speed's trim, which keeps
Newton on the attached-flow branch), a base scenario is run in process with the plant on that
trim (``simulator.blade_element.overrides.trim.speed_kt = V``), and the run is analysed by
:func:`rsra_tools.analysis.analyze` on the truth channel, exactly as ``rsra analyze`` would
judge its bag. A speed whose trim fails is reported (the residual of every equation) and the
sweep goes on with the next speed, starting again from the last converged trim.

Rows: ``speed_kt``, ``ok``, ``error``, the trim (controls, attitudes, power, residual) and, per
axis, the truth N/rev level before (open loop: the last ``before`` window of the run) and, for
a closed-loop base, after switch-on and the attenuation [dB] with the analysis's statistic
(``attenuation_ci95_db``, ``bound``: "two_sided" or "lower_95", a one-sided bound at the
noise floor). With a vibration controller, ``loop``: ``rsra run``'s discrete closed-loop check
at that speed (:func:`loop_check`); the sweep flies a speed that ``rsra run`` would refuse
and says so.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from rsra_common.config import ConfigError, deep_merge, load_yaml
from rsra_common.interfaces import ACCEL_FIELDS

from rsra_tools.analysis.report import attenuation_text
from rsra_tools.studies.judge import AXES as JUDGED_AXES

__all__ = ["parse_speeds", "sweep_airspeed", "plot_sweep", "loop_check", "AXES"]

#: power jump against the previous speed that flags a trim as a suspect stalled solution
STALL_POWER_RATIO = 1.8

#: Display order: the paper's three judged axes first, then the others in ACCEL_FIELDS order.
AXES = JUDGED_AXES + tuple(a for a in ACCEL_FIELDS if a not in JUDGED_AXES)


def parse_speeds(text: str) -> list[float]:
    """Parse a ``--speeds`` argument into flight speeds [kt].

    Parameters
    ----------
    text : str
        ``"start:stop:step"`` (stop included, step > 0, stop >= start) or a comma list
        ``"0,60,120"``.

    Returns
    -------
    list of float
        The speeds [kt], in the order given.

    Raises
    ------
    ConfigError
        Field ``--speeds``: not either form (or a bad range), no speed, or a speed outside
        [0, 180] kt.
    """
    try:
        if ":" in text:
            a, b, c = (float(x) for x in text.split(":"))
            if not c > 0 or b < a:
                raise ValueError
            n = int(np.floor((b - a) / c + 1e-9)) + 1
            out = [a + i * c for i in range(n)]
        else:
            out = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigError("--speeds", f"expected start:stop:step or a comma list, got {text!r}") from None
    if not out or min(out) < 0 or max(out) > 180:
        raise ConfigError("--speeds", f"speeds must lie in [0, 180] kt, got {text!r}")
    return out


def _trim_row(tr) -> dict:
    d = np.degrees
    c = tr.controls
    return {"theta_C_deg": float(d(c[1])), "A1s_deg": float(d(c[2])), "B1s_deg": float(d(c[0])),
            "theta_TR_deg": float(d(c[3])), "theta_deg": float(d(tr.theta)),
            "phi_deg": float(d(tr.phi)), "power_hp": tr.power_hp,
            "residual_normalised": tr.residual_normalised, "iterations": tr.iterations}


def sweep_airspeed(speeds, base_scenario: str = "forward_120kt_open_loop",
                   duration_s: float | None = None, overrides: dict | None = None,
                   log=None) -> list[dict]:
    """Trim, run and analyse ``base_scenario`` at each speed [kt]; one row per speed.

    The plant is the base scenario's (its ``blade_element.file``, e.g. a calibration beside
    the default), trimmed from the previous speed's trim and flown on the same file. A speed
    whose trim fails is a row with ``ok`` false and ``error`` (the sweep goes on).

    Parameters
    ----------
    speeds : sequence of float
        Flight speeds [kt], in the order the trim is continued.
    base_scenario : str
        Scenario name or path flown at each speed.
    duration_s : float, optional
        Run length [s] replacing the scenario's.
    overrides : dict, optional
        Merged into the blade-element parameters (``simulator.blade_element.overrides``) of
        every case after the base scenario's own (its ``trim`` excepted), e.g.
        ``{"fuselage": {"weight_lb": 18000}}``.
    log : callable, optional
        ``log(text)`` called with one progress line per speed.

    Returns
    -------
    list of dict
        Rows as the module docstring describes (``speed_kt``, ``ok``, ``error``, ``trim``,
        ``note``, ``axes``, ``loop`` with a vibration controller, ``wall_s`` [s]).

    Raises
    ------
    ConfigError
        A bad base scenario or bad parameters (from loading them).
    """
    from rsra_sim.blade_element.params import TrimError
    from rsra_sim.linearise import blade_element_plant
    from rsra_tools.analysis import analyze
    from rsra_tools.runs.inproc import run_inproc
    from rsra_tools.bag.memory import run_data
    from rsra_tools.runs.scenario import load_scenario, scenario_path
    base = load_yaml(scenario_path(base_scenario))
    be_base = (base.get("simulator") or {}).get("blade_element") or {}
    be_file = be_base.get("file") or None
    own = {k: v for k, v in (be_base.get("overrides") or {}).items() if k != "trim"}
    overrides = deep_merge(own, overrides or {})     # the trim speed is each case's own
    rows, prev = [], None
    for v in speeds:
        t0 = time.perf_counter()
        row: dict[str, Any] = {"speed_kt": float(v), "ok": False, "error": ""}
        try:
            _, tr = blade_element_plant(v, file=be_file, overrides=overrides, initial=prev)
        except TrimError as exc:
            row["error"] = f"trim failed: {exc}"
            rows.append(row)
            if log:
                log(f"{v:6.1f} kt: {row['error']}")
            continue
        row["trim"] = _trim_row(tr)
        row["note"] = ""
        if prev is not None and tr.power_hp > STALL_POWER_RATIO * prev.power_hp:
            # a converged trim can still be on the stalled-retreating-blade branch
            # (docs/notes/blade.md): flag a jump in power against the previous speed
            row["note"] = (f"suspect stalled solution: power {tr.power_hp:.0f} hp is "
                           f"{tr.power_hp / prev.power_hp:.1f}x that at {prev.speed_kt:g} kt")
        prev = tr
        be = deep_merge(overrides or {}, {"trim": {"speed_kt": float(v)}})
        d = deep_merge(base, {"simulator": {"plant": "blade_element",
                                            "blade_element": {"overrides": be}}})
        if duration_s is not None:
            d["duration_s"] = float(duration_s)
        with tempfile.TemporaryDirectory() as td:
            p = Path(td) / f"{Path(base_scenario).stem}_{v:g}kt.yaml"
            p.write_text(yaml.safe_dump(d))
            sc = load_scenario(str(p))
        # the plant trims itself cold at V; hand it the continued trim instead
        from rsra_sim.simulation import make_plant
        plant = make_plant(sc.model, sc.simulator_settings, trim_result=tr)
        if sc.vibration_controller:
            row["loop"] = loop_check(sc, plant)
        r = run_inproc(sc, plant=plant)
        if r.diverged:
            row["error"] = f"diverged: {r.diverged}"
        res = analyze(run_data(r))
        row["open_loop"] = bool(res["open_loop"])
        row["judged_on"] = res.get("judged_on")
        row["axes"] = {ax: {k: res["axes"][ax][k] for k in
                            ("n_rev_before", "n_rev_before_se", "n_rev_after", "attenuation_db",
                             "attenuation_ci95_db", "bound")}
                       for ax in AXES}
        row["ok"] = not r.diverged
        row["wall_s"] = time.perf_counter() - t0
        rows.append(row)
        if log:
            log(_row_line(row))
    return rows


def _row_line(row: dict) -> str:
    """The progress line of one speed's row (trim, open-loop levels, attenuation, loop)."""
    a = row["axes"]
    k = np.degrees(1.0)
    msg = (f"{row['speed_kt']:6.1f} kt: theta {row['trim']['theta_deg']:+.2f} deg, B1s "
           f"{row['trim']['B1s_deg']:+.2f} deg, {row['trim']['power_hp']:.0f} hp; N/rev "
           f"w_dot {a['w_dot']['n_rev_before']:.4f} ft/s^2, p_dot "
           f"{a['p_dot']['n_rev_before'] * k:.3f}, q_dot {a['q_dot']['n_rev_before'] * k:.3f}"
           " deg/s^2")
    if not row["open_loop"]:
        msg += ("; attenuation [dB] " + ", ".join(
            f"{ax} {attenuation_text(a[ax])}" for ax in ("w_dot", "p_dot", "q_dot")))
    if row.get("loop"):
        msg += f"; closed loop {row['loop']['verdict']}"
    return msg + f" ({row['wall_s']:.0f} s)" + (f"  ** {row['note']}" if row["note"] else "")


def loop_check(sc, plant) -> dict:
    """``rsra run``'s discrete closed-loop check on this speed's plant (its trim).

    The sweep itself runs the speed whatever the verdict.

    Parameters
    ----------
    sc : Scenario
        The scenario at this speed (with its vibration controller).
    plant : BladeElementPlant
        Its blade-element plant, trimmed (linearised here at the step rate).

    Returns
    -------
    dict
        ``verdict``: "stable", "airframe mode, runs" (only the SAS-only airframe's slow mode is
        unstable: ``rsra run`` warns and runs) or "REFUSED" (the vibration controller adds an
        unstable root: ``rsra run`` refuses it); ``spectral_radius``; the unstable roots s
        [1/s] (Im >= 0, as [re, im]) with the controller (``unstable``) and SAS only
        (``unstable_sas_only``).

    Raises
    ------
    NotModelled
        A part of the scenario the discrete model leaves out.
    """
    import dataclasses
    from rsra_common.interfaces import period_ns
    from rsra_sim.discrete_model import blade_element_loop_model
    from rsra_tools.stability.closed_loop import airframe_only_instability, closed_loop
    Ad, Bd, _, _ = blade_element_loop_model(plant, period_ns(sc.step_rate_hz) * 1e-9)
    lm = (Ad, Bd, plant.omega)
    full = closed_loop(sc, loop_model=lm)
    base = closed_loop(dataclasses.replace(sc, vibration_controller=False), loop_model=lm)
    if full.stable:
        verdict = "stable"
    elif airframe_only_instability(sc, full, base) is not None:
        verdict = "airframe mode, runs"
    else:
        verdict = "REFUSED"

    def unstable(cl):
        return [[float(z.real), float(z.imag)] for z in cl.s_plane if z.real > 0 and z.imag >= 0]
    return {"verdict": verdict, "spectral_radius": full.spectral_radius,
            "unstable": unstable(full), "unstable_sas_only": unstable(base)}


def plot_sweep(rows: list[dict], path, title: str = "") -> Path:
    """Plot the truth N/rev of w_dot [ft/s^2], p_dot and q_dot [deg/s^2] against airspeed.

    With a closed-loop base also the attenuation [dB]. Failed speeds and suspect stalled trims
    are marked.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`sweep_airspeed`.
    path : str or path-like
        The PNG written (parent directories made).
    title : str
        Figure title; empty for the default.

    Returns
    -------
    Path
        The path written.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [r for r in rows if r.get("axes")]
    bad = [r["speed_kt"] for r in rows if not r.get("axes")]
    closed = any(not r.get("open_loop", True) for r in ok)
    fig, axs = plt.subplots(2 if closed else 1, 1, figsize=(7, 6.5 if closed else 4),
                            squeeze=False, sharex=True)
    ax = axs[0, 0]
    v = np.array([r["speed_kt"] for r in ok])
    k = np.degrees(1.0)
    colour = {"p_dot": "C0", "q_dot": "C1", "w_dot": "C2"}
    for name, scale, lab in (("p_dot", k, "p_dot [deg/s²]"), ("q_dot", k, "q_dot [deg/s²]"),
                             ("w_dot", 1.0, "w_dot [ft/s²]")):
        y = np.array([r["axes"][name]["n_rev_before"] * scale for r in ok])
        ax.plot(v, y, "o-", color=colour[name], label=lab + (" open loop" if closed else ""))
        if closed:
            ya = np.array([np.nan if r["axes"][name]["n_rev_after"] is None
                           else r["axes"][name]["n_rev_after"] * scale for r in ok])
            ax.plot(v, ya, "x--", color=ax.lines[-1].get_color(), label=lab + " closed loop")
    for r in ok:
        if r.get("note"):
            ax.axvline(r["speed_kt"], color="orange", ls="--", lw=1)
            ax.text(r["speed_kt"], ax.get_ylim()[1] * 0.85, " stalled?", color="darkorange",
                    ha="right", va="top", fontsize=8)
    for b in bad:
        ax.axvline(b, color="r", ls=":", lw=1)
    if bad:
        ax.text(bad[0], ax.get_ylim()[1] * 0.95, " trim failed", color="r", va="top", fontsize=8)
    ax.set_ylabel("N/rev amplitude (truth)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "N/rev vibration against airspeed (blade-element plant)", fontsize=9)
    if closed:
        a2 = axs[1, 0]
        for name in ("w_dot", "p_dot", "q_dot"):
            y = np.array([np.nan if r["axes"][name]["attenuation_db"] is None
                          else r["axes"][name]["attenuation_db"] for r in ok])
            a2.plot(v, y, "o-", color=colour[name], label=name)
        a2.axhline(0, color="k", lw=0.8)
        a2.set_ylabel("attenuation [dB] (truth)")
        a2.grid(True, alpha=0.3)
        a2.legend(fontsize=8)
    axs[-1, 0].set_xlabel("airspeed [kt]")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
