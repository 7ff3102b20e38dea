"""Margins across airspeed: one set of gains, or a schedule? (pure: no rclpy)

For each airspeed V the blade-element plant is trimmed at V (continued from the previous
speed's trim) and linearised (the loop model of :mod:`rsra_tools.stability.loop_model`), and
the plant's own 14-state model at V is made as ``rsra linearise --speed-kt V`` makes it
(:func:`rsra_sim.linearise.linearise_blade_element`, 60 azimuths, the paper model's design
section). Then every design is flown on every speed's plant: the base scenario's gains
(e.g. the paper's hover gains), and the gains designed on the plant's own model at each V.
Each cell: the least damping ratio of the oscillatory modes (|Im s| > 1 rad/s), its mode,
and the multi-loop disk margin (:mod:`rsra_tools.stability.margins`).

:func:`schedule` answers the envelope question: the designs whose zeta >= ``ZETA_GOAL`` at
every speed, else the fewest designs (greedy cover) that hold it speed by speed.
"""
from __future__ import annotations

import dataclasses
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

__all__ = ["ZETA_GOAL", "margins_across_airspeed", "schedule", "airspeed_markdown",
           "plot_airspeed"]

#: The damping every oscillatory closed-loop mode should keep over the envelope (issue 27).
ZETA_GOAL = 0.03


def _scenario_at(base: str, v: float, model_file: str | None = None):
    from rsra_common.config import deep_merge, load_yaml
    from rsra_tools.runs.scenario import load_scenario, scenario_path
    d = load_yaml(scenario_path(base))
    be = ((d.get("simulator") or {}).get("blade_element") or {}).get("overrides") or {}
    be = deep_merge(be, {"trim": {"speed_kt": float(v)}})
    d = deep_merge(d, {"simulator": {"plant": "blade_element",
                                     "blade_element": {"overrides": be}}})
    if model_file:
        d["model_file"] = str(model_file)
    with tempfile.TemporaryDirectory() as td:
        p = Path(td) / f"{Path(base).stem}_{v:g}kt.yaml"
        p.write_text(yaml.safe_dump(d))
        sc = load_scenario(str(p))
    return dataclasses.replace(sc, name=f"{Path(base).stem}@{v:g}kt")


def _own_model_file(sc, v: float, trim_result) -> str:
    """The plant's own 14-state model at ``v`` [kt], linearised about ``trim_result`` (the
    continued trim) as ``rsra linearise`` does (60 azimuths); cached beside the loop models."""
    from rsra_common.model_write import template_design, write_model
    from rsra_common.paths import config_path
    from rsra_sim.linearise import AtTime, blade_element_layout, linearise_plant
    from rsra_sim.simulation import make_plant
    from rsra_tools.commands.linearise import model_from_linearisation
    from rsra_tools.stability.loop_model import cache_dir, cache_key
    path = cache_dir() / f"model-{cache_key(sc)}.yaml"
    if path.exists():
        return str(path)
    plant: Any = make_plant(sc.model, sc.simulator_settings, trim_result=trim_result)
    names = tuple(plant.model.state_names)
    layout = blade_element_layout(int(plant.n_blades), bool(plant.params.lag_enabled))
    F, G, _ = linearise_plant(AtTime(plant), trim_result.y0, trim_result.controls,
                              float(plant.omega), int(plant.n_blades), names, layout=layout,
                              n_psi=60, psi0=plant.psi0)
    template = str(config_path("rsra_hover_model.yaml"))
    model = model_from_linearisation(F, G, names, template, float(plant.omega),
                                     int(plant.n_blades), f"blade_element_{v:g}kt",
                                     f"blade-element plant linearised at {v:g} kt")
    path.parent.mkdir(parents=True, exist_ok=True)
    write_model(path, model, template_design(template),
                f"rsra margins --airspeeds: as rsra linearise --speed-kt {v:g} --n-psi 60")
    return str(path)


#: Largest airspeed step [kt] the trim is continued over (a 20-kt jump to 140 kt fails).
TRIM_STEP_KT = 10.0


def _trimmed_plants(base: str, speeds, progress=None) -> dict:
    """``{V: (scenario, loop model, own model file) or error text}``, the trim continued
    from speed to speed in steps of at most ``TRIM_STEP_KT``."""
    from rsra_sim.blade_element.params import TrimError
    from rsra_tools.stability import loop_model as lmod
    out: dict = {}
    prev, v_prev = None, 0.0
    for v in speeds:
        try:
            n = max(1, int(math.ceil((v - v_prev) / TRIM_STEP_KT - 1e-9)))
            steps: list = list(np.linspace(v_prev, v, n + 1)[1:-1]) if prev is not None else []
            for vi in steps:
                prev = lmod.trim_of(_scenario_at(base, float(vi)), prev)
            sc = _scenario_at(base, v)
            tr = lmod.trim_of(sc, prev)
            lm = lmod.plant_loop_model(sc, initial=tr)
            out[v] = (sc, lm, _own_model_file(sc, v, tr))
            prev, v_prev = tr, v
            if progress:
                progress(f"{v:g} kt: plant trimmed and linearised")
        except (TrimError, RuntimeError) as exc:
            out[v] = f"trim failed at {v:g} kt: {str(exc).splitlines()[0][:120]}"
            if progress:
                progress(out[v])
    return out


def _cell(sc, lm, margins: bool = True) -> dict:
    """One design on one speed's plant: zeta, its mode, and (``margins``) the multi-loop
    disk margin (mu bound)."""
    from rsra_tools.stability.closed_loop import closed_loop
    from rsra_tools.stability.margins import disk_margin, least_damped_mode
    cl = closed_loop(sc, loop_model=lm)
    m = least_damped_mode(cl)
    out = {"zeta": m.zeta if m else None, "freq_hz": m.freq_hz if m else None,
           "dominant": [n for n, _ in m.dominant[:2]] if m else [],
           "spectral_radius": cl.spectral_radius, "stable": cl.stable, "gain_db": None,
           "phase_deg": None}
    if margins:
        dm = disk_margin(cl)["multiloop"].to_dict()
        out.update(gain_db=dm["gain_db"], phase_deg=dm["phase_deg"],
                   margin_freq_hz=dm["freq_rad_s"] / (2 * math.pi))
    return out


def margins_across_airspeed(base: str, speeds, progress=None) -> list[dict]:
    """One row per flight speed: every design flown on the plant trimmed at that speed.

    Each row is ``{"speed_kt", "designs": {label: cell}}`` with the base scenario's gains
    (label ``base``) and the gains designed on the plant's own model at each speed that trimmed
    (``own@Vkt``); a cell holds ``zeta``, ``freq_hz`` [Hz], ``dominant``, ``spectral_radius``,
    ``stable``, and ``gain_db`` / ``phase_deg`` (the multi-loop disk margin, only for ``base``
    and the speed's own design; ``None`` otherwise). A speed that does not trim is a row with
    ``error`` and empty ``designs``.

    Parameters
    ----------
    base : str
        Scenario name or path (:func:`rsra_tools.runs.scenario.scenario_path`); its plant is
        switched to the blade-element one, trimmed at each speed.
    speeds : sequence of float
        Flight speeds [kt], in the order the trim is continued (from 0 kt, in steps of at most
        ``TRIM_STEP_KT``).
    progress : callable, optional
        ``progress(text)`` called once per speed trimmed and per row.

    Returns
    -------
    list of dict
        One row per entry of ``speeds``, in their order.

    Raises
    ------
    rsra_common.config.ConfigError
        A bad base scenario (from loading it). A ``TrimError`` or ``RuntimeError`` of the trim
        is not raised: it becomes that speed's ``error``.
    """
    plants = _trimmed_plants(base, speeds, progress)
    good = [v for v in speeds if not isinstance(plants[v], str)]
    rows = []
    for v in speeds:
        if isinstance(plants[v], str):
            rows.append({"speed_kt": v, "error": plants[v], "designs": {}})
            continue
        sc, lm, _ = plants[v]
        row = {"speed_kt": v, "designs": {"base": _cell(sc, lm)}}
        for vd in good:
            scd = _scenario_at(base, v, plants[vd][2])
            row["designs"][f"own@{vd:g}kt"] = _cell(scd, lm, margins=vd == v)
        rows.append(row)
        if progress:
            b, o = row["designs"]["base"], row["designs"][f"own@{v:g}kt"]
            progress(f"{v:g} kt: base gains zeta {_z(b)}, own gains zeta {_z(o)}")
    return rows


def _z(cell) -> str:
    return "-" if cell["zeta"] is None else f"{100 * cell['zeta']:.2f} %"


def schedule(rows: list[dict], goal: float = ZETA_GOAL) -> dict:
    """The designs that hold ``zeta >= goal`` at every speed, else a greedy cover of the speeds.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`margins_across_airspeed`; rows with no designs (trim failed) are
        ignored.
    goal : float
        Least damping ratio a design must keep (a fraction, not %).

    Returns
    -------
    dict
        ``{"goal", "single": [designs holding it at every speed], "schedule": [(design,
        [speeds held])], "uncovered": [speeds no design holds]}``.

    Raises
    ------
    IndexError
        If no row has designs.
    """
    rows = [r for r in rows if r["designs"]]
    designs = list(rows[0]["designs"])
    holds = {d: [r["speed_kt"] for r in rows if (r["designs"][d]["zeta"] or -1) >= goal]
             for d in designs}
    single = [d for d in designs if len(holds[d]) == len(rows)]
    left = [r["speed_kt"] for r in rows]
    plan = []
    while left:
        best = max(designs, key=lambda d: sum(1 for s in left if s in holds[d]))
        got = [s for s in left if s in holds[best]]
        if not got:
            break
        plan.append((best, got))
        left = [s for s in left if s not in got]
    return {"goal": goal, "single": single, "schedule": plan, "uncovered": left}


def airspeed_markdown(base: str, rows: list[dict]) -> str:
    """The damping matrix (design x flight speed) and the schedule answer, as Markdown.

    Parameters
    ----------
    base : str
        The base scenario's name, quoted in the text.
    rows : list of dict
        Rows of :func:`margins_across_airspeed`; rows with an ``error`` are listed as not
        evaluated.

    Returns
    -------
    str
        The Markdown text, ending in a newline.

    Raises
    ------
    IndexError
        If no row has designs.
    """
    errors = [r["error"] for r in rows if not r["designs"]]
    rows = [r for r in rows if r["designs"]]
    designs = list(rows[0]["designs"])
    head = "| gains \\ flown at | " + " | ".join(f"{r['speed_kt']:g} kt" for r in rows) + " |"
    lines = [f"Least damping zeta [%] (|Im s| > 1 rad/s) of each design on the blade-element "
             f"plant trimmed at each speed, with the multi-loop disk gain margin [dB] for the "
             f"base gains and for each speed's own gains at that speed (base = the gains of "
             f"`{base}`; own@V: designed on the plant's own linearisation at V):", "",
             head, "|---|" + "---|" * len(rows)]
    for d in designs:
        cells = []
        for r in rows:
            c = r["designs"][d]
            g = "" if c["gain_db"] is None else \
                f" / {c['gain_db']:.2f} dB{'' if c.get('stable', True) else ' †'}"
            cells.append(f"{_z(c)}{g}")
        lines.append(f"| {d} | " + " | ".join(cells) + " |")
    s = schedule(rows)
    lines += ["", "†: the loop has an unstable root (at speed the SAS-only airframe's slow "
                  "mode): the disk figure is not a margin.",
              "", f"Designs holding zeta >= {100 * s['goal']:.0f} % at every speed: "
                  f"{', '.join(s['single']) or 'none'}.",
              "Schedule (greedy cover): " + ("; ".join(
                  f"{d} for {', '.join(f'{v:g}' for v in vs)} kt" for d, vs in s["schedule"])
                  or "none") + (f"; no design holds it at {s['uncovered']} kt"
                                if s["uncovered"] else "") + "."]
    lines += [f"Not evaluated: {e}." for e in errors]
    return "\n".join(lines) + "\n"


def plot_airspeed(rows: list[dict], path, title: str = "") -> Path:
    """Plot zeta [%] against airspeed for the base gains and each speed's own gains.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`margins_across_airspeed`; rows without designs are left out.
    path : str or path-like
        Where the figure is written (:func:`rsra_tools.stability.plots.save_figure`).
    title : str
        Figure title; empty for the default.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    IndexError
        If no row has designs.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [r for r in rows if r["designs"]]
    v = np.array([r["speed_kt"] for r in rows])
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, d in enumerate(rows[0]["designs"]):
        z = np.array([math.nan if r["designs"][d]["zeta"] is None
                      else 100 * r["designs"][d]["zeta"] for r in rows])
        ax.plot(v, z, "o-" if d == "base" else ".--", lw=2 if d == "base" else 1,
                color="k" if d == "base" else f"C{i}", label=d)
    own = [100 * r["designs"][f"own@{r['speed_kt']:g}kt"]["zeta"] for r in rows]
    ax.plot(v, own, "s", ms=9, mfc="none", color="r", label="own gains at their speed")
    ax.axhline(100 * ZETA_GOAL, color="g", ls=":", label=f"{100 * ZETA_GOAL:.0f} % goal")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("airspeed [kt]")
    ax.set_ylabel("least damping ratio [%]")
    ax.set_ylim(max(ax.get_ylim()[0], -10), None)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title or "closed-loop damping across airspeed", fontsize=9)
    fig.tight_layout()
    from rsra_tools.stability.plots import save_figure
    return save_figure(fig, plt, path)
