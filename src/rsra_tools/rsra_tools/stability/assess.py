"""``rsra margins``' work: one scenario's loops, margins, perturbations (pure: no rclpy).

:func:`loop_margins` judges one discrete loop (damping and its mode, disk margins at the plant
input); :func:`assess` does it for the scenario in lockstep and in real time (the pipeline
and the compensation ``realtime_defaults`` add), then the perturbation table
(:func:`rsra_tools.stability.search.perturbation_table`) on the scenario's own clock, and for
an HHC scenario the update's convergence under the perturbations
(:mod:`rsra_tools.stability.hhc`). :func:`markdown` formats the result.
"""
from __future__ import annotations

import math
import time

from rsra_tools.stability.margins import disk_margin, least_damped_mode
from rsra_tools.stability.perturb import PERTURBATIONS

__all__ = ["loop_margins", "assess", "markdown", "margins_row", "CHANNELS"]

#: The plant inputs, in the model's control order (the loop is broken at all of them).
CHANNELS = ("B1s", "theta_C", "A1s", "theta_TR")


def loop_margins(cl, *, mu: bool = True) -> tuple[dict, dict]:
    """Damping and disk margins of one discrete loop: ``(summary, disk)``.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete closed loop (:func:`rsra_tools.stability.closed_loop.closed_loop`).
    mu : bool
        Compute the structured (mu) multi-loop bound as well as the sigma_max one
        (:func:`rsra_tools.stability.margins.disk_margin`).

    Returns
    -------
    summary : dict
        JSON-able: ``rate_hz``, ``spectral_radius``, ``stable``, the delay steps, ``mode``,
        ``least_damped`` (a mode's dict or ``None``), ``disk_margin_valid`` (false when the
        nominal loop is unstable: the figures then bound nothing), ``disk_margin``
        (``multiloop``, ``multiloop_sigma``, ``per_loop`` by channel) and ``notes``.
    disk : dict
        The raw result of :func:`rsra_tools.stability.margins.disk_margin` (curves for plots).
    """
    mode = least_damped_mode(cl)
    dm = disk_margin(cl, mu=mu)
    names = list(CHANNELS[: cl.input_matrix.shape[1]])
    summary = {
        "rate_hz": cl.rate_hz, "spectral_radius": cl.spectral_radius, "stable": cl.stable,
        "accelerometer_delay_steps": cl.delay_steps,
        "command_delay_steps": cl.command_delay_steps,
        "compensated_steps": cl.loop_delay_steps, "mode": cl.mode or "SAS only",
        "least_damped": mode.to_dict() if mode else None,
        # a disk margin bounds the perturbation that destabilises a STABLE loop: with an
        # unstable (slow airframe) root already there, the figures bound nothing
        "disk_margin_valid": cl.stable,
        "disk_margin": {"multiloop": dm["multiloop"].to_dict(),
                        "multiloop_sigma": dm["multiloop_sigma"].to_dict(),
                        "per_loop": {n: m.to_dict() for n, m in zip(names, dm["per_loop"])}},
        "notes": list(cl.notes)}
    return summary, dm


def _scenarios(name: str, controller_type: str | None):
    from rsra_tools.runs.scenario import load_scenario
    return {clock: load_scenario(name, clock_mode=clock, controller_type=controller_type)
            for clock in ("lockstep", "realtime")}


def assess(name: str, *, controller_type: str | None = None, table: bool = True,
           table_clock: str = "lockstep", names=None, progress=None) -> tuple[dict, dict]:
    """Loops, margins and perturbation table of scenario ``name``: ``(report, curves)``.

    Parameters
    ----------
    name : str
        Scenario name or path.
    controller_type : str, optional
        Controller type to load the scenario with (overrides the scenario's).
    table : bool
        Also compute the perturbation table (or, for an HHC scenario, its convergence table).
    table_clock : str
        The clock (``"lockstep"`` or ``"realtime"``) the tables are computed on.
    names : sequence of str, optional
        Perturbation names (keys of ``PERTURBATIONS``) for the table; all when ``None``.
    progress : callable, optional
        ``progress(text)`` called per loop and per table entry.

    Returns
    -------
    report : dict
        JSON-able: scenario facts, ``loops`` (per clock, from :func:`loop_margins`), and
        ``perturbations`` or ``hhc`` when ``table``, and ``cpu_s`` [s].
    curves : dict
        Disk-margin curves per clock, for the plots.

    Raises
    ------
    rsra_common.config.ConfigError
        A bad scenario, or a loop the discrete model does not include (NotModelled is a
        ValueError).
    KeyError
        A ``table_clock`` other than ``"lockstep"`` or ``"realtime"``.
    """
    import dataclasses
    from rsra_tools.stability.search import loop_on, perturbation_table
    t0 = time.process_time()
    scs = _scenarios(name, controller_type)
    sc = scs[table_clock]
    hhc = sc.vibration_controller and sc.controller_type == "hhc"
    report: dict = {"scenario": name, "description": sc.description,
                    "plant": sc.simulator_settings.plant, "model_file": sc.model_file,
                    "controller": sc.controller_type if sc.vibration_controller else "none",
                    "table_clock": table_clock, "loops": {}}
    curves = {}
    for clock, s in scs.items():
        if hhc:    # the HHC updates once per revolution: the continuous loop is plant + SAS
            s = dataclasses.replace(s, vibration_controller=False)
        summary, dm = loop_margins(loop_on(s))
        report["loops"][clock] = summary
        curves[clock] = dm
        if progress:
            progress(f"{clock}: {_mode_line(summary)}")
    if hhc:
        report["loops_note"] = ("HHC: the discrete loops are the plant + SAS (the HHC "
                                "updates once per revolution; its convergence is below)")
    if table and not hhc:
        rows = perturbation_table(sc, names, progress=(lambda f: progress(
            f"  {PERTURBATIONS[f.name].label} {'down' if f.direction < 0 else 'up'}: "
            f"{f.text()} ({f.evaluations} loops)")) if progress else None)
        report["perturbations"] = [r.to_dict() for r in rows]
    if hhc and table:
        from rsra_tools.stability.hhc import hhc_convergence_table
        report["hhc"] = hhc_convergence_table(sc, names, progress=progress)
    report["cpu_s"] = time.process_time() - t0
    return report, curves


def _mode_line(summary: dict) -> str:
    m = summary["least_damped"]
    d = summary["disk_margin"]["multiloop"]
    z = f"zeta {m['zeta']:.4f} at {m['freq_hz']:.3f} Hz" if m else "no oscillatory mode"
    return (f"{z}; multi-loop disk margin {_num(d['gain_db'], '.2f')} dB / "
            f"{_num(d['phase_deg'], '.1f')} deg at {d['freq_rad_s'] / (2 * math.pi):.3f} Hz"
            f"{_invalid(summary)}")


def _invalid(lp: dict) -> str:
    return "" if lp.get("disk_margin_valid", True) else \
        " (NOT a margin: the nominal loop is unstable)"


def _num(x, fmt: str) -> str:
    return "inf" if x is None else format(x, fmt)


def margins_row(report: dict, clock: str = "lockstep") -> dict:
    """The short row of a report (README table): zeta, its mode, the disk margins.

    Parameters
    ----------
    report : dict
        A report of :func:`assess`.
    clock : str
        Which loop of the report (``"lockstep"`` or ``"realtime"``).

    Returns
    -------
    dict
        ``scenario``, ``zeta``, ``freq_hz`` [Hz], ``dominant`` (two state names), ``gain_db``
        [dB], ``phase_deg`` [deg], ``spectral_radius``.

    Raises
    ------
    KeyError
        A ``clock`` the report has no loop for.
    """
    lp = report["loops"][clock]
    m = lp["least_damped"] or {}
    d = lp["disk_margin"]["multiloop"]
    return {"scenario": report["scenario"], "zeta": m.get("zeta"),
            "freq_hz": m.get("freq_hz"), "dominant": [n for n, _ in m.get("dominant", [])[:2]],
            "gain_db": d["gain_db"], "phase_deg": d["phase_deg"],
            "spectral_radius": lp["spectral_radius"]}


def markdown(report: dict) -> str:
    """The report as Markdown: the loops, then the perturbation (or HHC) table.

    Parameters
    ----------
    report : dict
        A report of :func:`assess`.

    Returns
    -------
    str
        The Markdown text, ending in a newline.
    """
    out = [f"# Margins: {report['scenario']}", "", report["description"], "",
           f"plant {report['plant']}, controller {report['controller']}, gains designed on "
           f"`{report['model_file'].split('/')[-1]}`", ""]
    if report.get("loops_note"):
        out += [report["loops_note"], ""]
    out += ["| loop | spectral radius | least zeta | its mode | multi-loop disk margin (mu) "
            "| sigma_max bound | per loop (gain dB / phase deg) |", "|---|---|---|---|---|---|---|"]
    for clock, lp in report["loops"].items():
        m = lp["least_damped"]
        d, ds = lp["disk_margin"]["multiloop"], lp["disk_margin"]["multiloop_sigma"]
        per = ", ".join(f"{n} {_num(v['gain_db'], '.2f')}/{_num(v['phase_deg'], '.1f')}"
                        for n, v in lp["disk_margin"]["per_loop"].items())
        mode = (f"{m['freq_hz']:.3f} Hz, s = {m['s'][0]:+.4f}{m['s'][1]:+.2f}j; "
                + ", ".join(f"{n} {w:.0%}" for n, w in m["dominant"][:3])) if m else "-"
        out.append(f"| {clock} ({lp['command_delay_steps']} command, "
                   f"{lp['accelerometer_delay_steps']} sensor steps) | "
                   f"{lp['spectral_radius']:.5f} | {_num(m and m['zeta'], '.4f')} | {mode} | "
                   f"{_num(d['gain_db'], '.2f')} dB / {_num(d['phase_deg'], '.1f')} deg at "
                   f"{d['freq_rad_s'] / (2 * math.pi):.2f} Hz{_invalid(lp)} | "
                   f"{_num(ds['gain_db'], '.2f')} dB "
                   f"/ {_num(ds['phase_deg'], '.1f')} deg | {per} |")
    if report.get("perturbations"):
        out += ["", f"Smallest one-at-a-time plant change that destabilises the loop "
                    f"({report['table_clock']}; controller as designed; '> X': none up to "
                    f"the search limit X):", "", "| perturbation | down | up |", "|---|---|---|"]
        by = {(r["name"], r["direction"]): r for r in report["perturbations"]}
        for n, p in PERTURBATIONS.items():
            if (n, -1) in by:
                out.append(f"| {p.label} [{p.unit}] | {by[(n, -1)]['text']} | "
                           f"{by[(n, 1)]['text']} |")
    if report.get("hhc"):
        from rsra_tools.stability.hhc import hhc_markdown
        out += ["", hhc_markdown(report["hhc"])]
    return "\n".join(out) + "\n"
