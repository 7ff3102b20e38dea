"""Reports and the calibrated file of ``rsra fit-plant`` (:mod:`.fit_plant`): the acceptance
per path, the path / parameter / check tables, the JSON report, and the calibrated
blade-element file in which every value carries its provenance (written atomically, after a
round-trip validation)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np

from rsra_common.config import load_yaml

from .fit_plant_types import (CROSS_FLOOR_DB, DOMINANT, PATH_INPUTS, PATH_OUTPUTS, RELATIVE,
                              Evaluation, FitResult, at_bound)

__all__ = ["acceptance", "path_table", "parameter_table", "checks_table", "report_dict",
           "calibrated_text", "write_calibrated", "path_summary", "bound_flags", "at_bound_text",
           "robust_table", "calibration_line"]


# -- reports --------------------------------------------------------------------------------

def _db(x):
    return 20 * math.log10(max(abs(x), 1e-300))


def acceptance(H: np.ndarray, Ht: np.ndarray) -> list:
    """The acceptance per path of a fitted transfer matrix against the target.

    Dominant paths: within 25 % in magnitude and 15 deg in phase; cross paths: within a
    factor 3, or >= 30 dB below their output's dominant path (of the fitted plant).

    Parameters
    ----------
    H, Ht : ndarray, shape (6, 3), complex
        The fitted plant's and the target's transfer matrices (PATH_OUTPUTS x PATH_INPUTS).

    Returns
    -------
    list of tuple
        ``(output, input, kind, ok, ratio, dphase_deg)`` per path, ``kind`` ``"dominant"`` or
        ``"cross"``, ``ratio = |H| / |Ht|``.
    """
    rows = []
    for i, o in enumerate(PATH_OUTPUTS):
        Df = max(abs(H[i, j]) for j, inp in enumerate(PATH_INPUTS) if (o, inp) in DOMINANT)
        for j, inp in enumerate(PATH_INPUTS):
            ratio = abs(H[i, j]) / abs(Ht[i, j])
            dph = math.degrees(float(np.angle(H[i, j] / Ht[i, j])))
            if (o, inp) in DOMINANT:
                ok = abs(ratio - 1) <= 0.25 and abs(dph) <= 15
                kind = "dominant"
            else:
                below = _db(H[i, j]) - _db(Df)
                ok = (1 / 3 <= ratio <= 3) or below <= CROSS_FLOOR_DB
                kind = "cross"
            rows.append((o, inp, kind, bool(ok), ratio, dph))
    return rows


def path_table(H: np.ndarray, Ht: np.ndarray, title: str = "fitted") -> str:
    """The path table as text: target and fitted magnitude and phase, ratio, acceptance.

    Parameters
    ----------
    H, Ht : ndarray, shape (6, 3), complex
        The plant's and the target's transfer matrices.
    title : str
        The plant's column heading.

    Returns
    -------
    str
        Lines joined by newlines, ending with the count and :func:`path_summary`.
    """
    lines = [f"N/rev paths, target against {title} (magnitude per rad [ft/s^2 | rad/s^2 | rad], "
             "phase [deg]); dominant: 25 % and 15 deg; cross: factor 3 or <= -30 dB of the "
             "output's dominant path",
             f"  {'output':8} {'input':8} {'kind':9} {'target':>20} {title:>20} {'ratio':>7} "
             f"{'dphase':>7} {'dB re dom':>9}  ok"]
    acc = acceptance(H, Ht)
    for (o, inp, kind, ok, ratio, dph) in acc:
        i, j = PATH_OUTPUTS.index(o), PATH_INPUTS.index(inp)
        Df = max(abs(H[i, jj]) for jj, n in enumerate(PATH_INPUTS) if (o, n) in DOMINANT)
        t, f = Ht[i, j], H[i, j]
        lines.append(f"  {o:8} {inp:8} {kind:9} {abs(t):11.4g} {math.degrees(np.angle(t)):+7.1f}"
                     f"  {abs(f):11.4g} {math.degrees(np.angle(f)):+7.1f}  {ratio:7.3f} "
                     f"{dph:+7.1f} {_db(f) - _db(Df):9.1f}  {'yes' if ok else 'NO'}")
    n_ok = sum(r[3] for r in acc)
    lines.append(f"  {n_ok} of {len(acc)} paths inside the acceptance")
    lines.append("  " + path_summary(acc))
    return "\n".join(lines)


#: the outputs of each group of the path summary
FUSELAGE_OUTPUTS = ("w_dot", "p_dot", "q_dot")
ROTOR_OUTPUTS = ("beta_0", "beta_1c", "beta_1s")


def path_summary(acc: list) -> str:
    """The acceptance counted per group, naming the failing dominant paths.

    Fuselage paths (w_dot, p_dot, q_dot: what the vibration controller attenuates) and rotor
    (flapping) paths, each dominant and cross.

    Parameters
    ----------
    acc : list of tuple
        Rows of :func:`acceptance`.

    Returns
    -------
    str
        One line.
    """
    parts = []
    for title, outs in (("fuselage", FUSELAGE_OUTPUTS), ("rotor (flapping)", ROTOR_OUTPUTS)):
        rows = [r for r in acc if r[0] in outs]
        dom = [r for r in rows if r[2] == "dominant"]
        cross = [r for r in rows if r[2] == "cross"]
        bad = [f"{o}/{i}" for o, i, k, ok, _, _ in dom if not ok]
        parts.append(f"{title} paths: {sum(r[3] for r in rows)} of {len(rows)} "
                     f"(dominant {sum(r[3] for r in dom)} of {len(dom)}"
                     f"{', failing ' + ', '.join(bad) if bad else ''}; cross "
                     f"{sum(r[3] for r in cross)} of {len(cross)})")
    return "; ".join(parts)


def bound_flags(bounds, values: Mapping) -> dict:
    """Which bound each fitted parameter is at (within 0.5 % of its range, in unit coordinates).

    Parameters
    ----------
    bounds : FitBounds
    values : mapping of str to float
        Name -> value; must hold every fitted parameter.

    Returns
    -------
    dict
        Name -> ``'lower'``, ``'upper'`` or ``''``.

    Raises
    ------
    KeyError
        A fitted parameter missing from ``values``.
    """
    return {p.name: at_bound(p.to_unit(values[p.name])) for p in bounds.fitted}


def at_bound_text(bounds, values: Mapping, checks: Mapping | None = None) -> str:
    """One line: the fitted parameters at a bound, with their values, and the active constraints.

    Active (from ``checks``): the blade weight within 0.5 % of its range of a limit, the
    inertia triangle inequality within 0.5 % of equality.

    Parameters
    ----------
    bounds : FitBounds
    values : mapping of str to float
        Name -> value of every fitted parameter.
    checks : mapping, optional
        The checks of :func:`.fit_plant_checks.physical_checks`; none reported without.

    Returns
    -------
    str
    """
    flags = bound_flags(bounds, values)
    hit = [f"{n} ({values[n]:.6g}, {f})" for n, f in flags.items() if f]
    active = []
    if checks:
        tri = checks.get("inertia_triangle", {}).get("value")
        if tri is not None and abs(tri) < 5e-3:
            active.append(f"inertia triangle I1 + I2 >= I3 ({tri:+.4f})")
        wb = checks.get("blade_weight_lb", {}).get("value")
        if wb is not None and "blade_weight_lb" in bounds.constraints:
            lo, hi, _ = bounds.constraints["blade_weight_lb"]
            for lim, name in ((lo, "lower"), (hi, "upper")):
                if abs(wb - lim) < 5e-3 * (hi - lo):
                    active.append(f"blade weight {wb:.1f} lb ({name} limit)")
    return (f"at a bound: {len(hit)} of {len(flags)} fitted parameters"
            + (": " + ", ".join(hit) if hit else "")
            + (f"; active constraints: {', '.join(active)}" if active else ""))


def robust_table(ev: Evaluation, spec) -> str:
    """The robust closed loop per case: least damping, its root, and whether it meets the goal.

    Parameters
    ----------
    ev : Evaluation
        Its ``robust`` (label -> (zeta_min, root)).
    spec : RobustLoopSpec
        The constraint (``scenario``, ``min_frequency`` [rad/s], ``min_damping``).

    Returns
    -------
    str
        The table's lines; empty when ``ev.robust`` is empty.
    """
    if not ev.robust:
        return ""
    lines = [f"closed loop of {spec.scenario} (gains + SAS, the discrete loop `rsra run` checks) "
             f"on the plant and its perturbations (least zeta of the roots with |Im s| > "
             f"{spec.min_frequency:g} rad/s; needs >= {spec.min_damping:g}):"]
    for label, (z, s) in ev.robust.items():
        lines.append(f"  {label:52} zeta {z:+.4f}  s = {s.real:+.3f} {s.imag:+.2f}j  "
                     f"{'ok' if z >= spec.min_damping else 'BELOW'}")
    worst = min(ev.robust.items(), key=lambda kv: kv[1][0])
    lines.append(f"  least: {worst[0]} zeta {worst[1][0]:+.4f} "
                 f"({'met' if worst[1][0] >= spec.min_damping else 'NOT met: binding'})")
    return "\n".join(lines)


def parameter_table(res: FitResult) -> str:
    """The parameter table as text: start, fitted, 1-sigma, bounds, source, and correlations.

    Parameters
    ----------
    res : FitResult

    Returns
    -------
    str
        Lines joined by newlines; relative parameters also as their physical value, and the
        pairs with correlation ``|r| >= 0.7``.
    """
    lines = ["parameters (fitted: 1-sigma from the Gauss-Newton Hessian J^T J scaled by the "
             "residual variance)",
             f"  {'name':17} {'start':>11} {'fitted':>11} {'1-sigma':>10} {'lower':>10} "
             f"{'upper':>10}  at bound  source"]
    for p in res.bounds.parameters:
        v0, v = res.start.values[p.name], res.best.values[p.name]
        s = res.sigma.get(p.name)
        lines.append(f"  {p.name:17} {v0:11.5g} {v:11.5g} "
                     f"{(f'{s:10.3g}' if s is not None else '     fixed'):>10} {p.lower:10.5g} "
                     f"{p.upper:10.5g}  {res.at_bound.get(p.name, '') or '-':8}  "
                     f"{'(PROVISIONAL) ' if p.provisional else ''}{p.source[:60]}")
    for p in res.bounds.parameters:
        if p.name in RELATIVE:
            lines.append(f"  {p.name} = {res.best.values[p.name]:.4g} {p.unit}: {p.key} = "
                         f"{res.best.physical.get(p.key, float('nan')):.6g} "
                         f"({RELATIVE[p.name]})")
    fitted = res.bounds.fitted
    C = res.correlation
    pairs = []
    for a in range(len(fitted)):
        for b in range(a + 1, len(fitted)):
            if np.isfinite(C[a, b]) and abs(C[a, b]) >= 0.7:
                pairs.append((abs(C[a, b]), fitted[a].name, fitted[b].name, C[a, b]))
    pairs.sort(reverse=True)
    lines.append("correlations |r| >= 0.7 (the fit cannot separate these): " +
                 (", ".join(f"{x} ~ {y} {r:+.2f}" for _, x, y, r in pairs) or "none"))
    return "\n".join(lines)


def checks_table(ev: Evaluation) -> str:
    """The physicality checks of an evaluation as text.

    Parameters
    ----------
    ev : Evaluation
        Its ``checks`` must hold every entry of :func:`.fit_plant_checks.physical_checks`.

    Returns
    -------
    str

    Raises
    ------
    KeyError
        A check missing from ``ev.checks``.
    """
    c = ev.checks
    hf = c["hub_force_per_tilt"]["value"]
    lines = ["physicality checks",
             "  steady hub force per rad of disc tilt (fuselage held): " +
             ", ".join(f"{k}: {m:.2f} g at {a:+.1f} deg from the tilt" for k, (m, a) in hf.items())
             + f"  [{'ok' if c['hub_force_per_tilt']['ok'] else 'NOT ok'}: "
             f"{c['hub_force_per_tilt']['expect']}]",
             f"  inertia triangle inequality: (I1 + I2 - I3)/I3 = "
             f"{c['inertia_triangle']['value']:+.3f} [{'ok' if c['inertia_triangle']['ok'] else 'VIOLATED'}]",
             f"  blade weight {c['blade_weight_lb']['value']:.0f} lb "
             f"[{'ok' if c['blade_weight_lb']['ok'] else 'OUTSIDE'} {c['blade_weight_lb']['expect']}]",
             "  trim attitude theta {:+.2f}, phi {:+.2f} deg ({})".format(
                 *c["trim_attitude_deg"]["value"], c["trim_attitude_deg"]["expect"])]
    return "\n".join(lines)


# -- the calibrated file ----------------------------------------------------------------------

def _emit(node, prov, prefix, indent, lines):
    pad = "  " * indent
    for k, v in node.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            lines.append(f"{pad}{k}:")
            _emit(v, prov, key + ".", indent + 1, lines)
        elif isinstance(v, list):
            lines.append(f"{pad}{k}:{'  # ' + prov[key] if key in prov else ''}")
            for it in v:
                inner = ", ".join(f"{a}: {_scalar(b)}" for a, b in it.items())
                lines.append(f"{pad}  - {{{inner}}}")
        else:
            c = prov.get(key, "")
            lines.append(f"{pad}{k}: {_scalar(v)}" + (f"  # {c}" if c else ""))


def _scalar(v):
    if isinstance(v, str):
        import json
        return json.dumps(v)               # a YAML double-quoted scalar
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        s = repr(float(f"{v:.6g}"))
        if "e" in s and "." not in s.split("e")[0]:
            s = s.replace("e", ".0e")          # YAML 1.1 reads 1e-07 as a string
        return s
    return str(v)


def calibrated_text(res: FitResult, base_file: str | None, base_overrides=None,
                    command: str = "") -> tuple:
    """The calibrated blade_element.yaml: every key of the base file, with its provenance.

    Each fitted value is marked with its fit, bounds, source and 1-sigma, each fixed one with
    its source; a ``calibration`` key (:func:`calibration_line`) comes first.

    Parameters
    ----------
    res : FitResult
    base_file : str, optional
        The base blade-element file; default the shipped ``blade_element.yaml``.
    base_overrides : mapping, optional
        Merged onto the base file first.
    command : str
        The command line recorded in the header.

    Returns
    -------
    text : str
        The YAML text with comments.
    data : dict
        The same values as data.

    Raises
    ------
    rsra_common.config.ConfigError
        The base file cannot be read.
    """
    from rsra_common.config import deep_merge
    from rsra_common.paths import config_path
    src = str(base_file or config_path("blade_element.yaml"))
    data = deep_merge(load_yaml(src), dict(base_overrides or {}))
    prov = {}
    for p in res.bounds.parameters:
        v = res.best.values[p.name]
        node = data
        parts = p.key.split(".")
        for part in parts[:-1]:
            node = node[part]
        node[parts[-1]] = float(f"{res.best.physical.get(p.key, v):.6g}")
        rel = f" {p.unit} ({p.name})" if p.name in RELATIVE else ""
        if p.fit:
            s = res.sigma.get(p.name, float("nan"))
            ab = res.at_bound.get(p.name, "")
            sd = f" +/- {s:.2g}" if math.isfinite(s) else " (evaluated, not refit)"
            prov[p.key] = (f"fit-plant: {v:.6g}{rel}{sd}"
                           f"{' AT ' + ab.upper() + ' BOUND' if ab else ''}"
                           f" in [{p.lower:g}, {p.upper:g}] ({p.confidence or '-'}"
                           f"{', provisional' if p.provisional else ''}; {p.source})")
        else:
            prov[p.key] = f"fixed in the fit{': ' + format(v, '.6g') + rel if rel else ''} ({p.source})"
    data = {"calibration": calibration_line(res.bounds, res.best), **{k: v for k, v in data.items()
                                                            if k != "calibration"}}
    lines = ["# Blade-element RSRA plant calibrated by `rsra fit-plant` (gray-box model renovation).",
             f"# command: {command}" if command else "# command: rsra fit-plant",
             f"# target: {res.target_file or 'config/rsra_hover_model.yaml'}; bounds: {res.bounds.path}",
             f"# base: {src}; cost {res.cost_start:.4f} -> {res.cost:.4f} ({res.n_eval} evaluations)",
             "# Every fitted value carries its provenance; every other value is the base file's",
             "# (sources in src/rsra_sim/PHYSICS_BLADE_ELEMENT.md).", ""]
    _emit(data, prov, "", 0, lines)
    return "\n".join(lines) + "\n", data


def calibration_line(bounds, ev: Evaluation | None = None) -> str:
    """What a calibration contains, said wherever its plant is shown.

    The file's ``calibration`` key, printed by ``rsra run``, and fit-plant's output.

    Parameters
    ----------
    bounds : FitBounds
        Calibration (a) without a robust closed loop, (b) with one.
    ev : Evaluation, optional
        With it, (b) also says whether the robust constraint is met there, and its least
        damping.

    Returns
    -------
    str
    """
    from .fit_plant_robust import CHOSEN_TO_FLY
    spec = bounds.closed_loop
    if spec is None:
        return ("calibration (a): fitted to the paper's F, G only (no closed-loop term); the "
                "paper's gains on it are a prediction")
    txt = f"calibration (b): {CHOSEN_TO_FLY.format(zmin=spec.min_damping)} ({spec.scenario})"
    if ev is not None and ev.robust:
        label, (z, _) = min(ev.robust.items(), key=lambda kv: kv[1][0])
        txt += (f"; constraint {'met' if z >= spec.min_damping else 'NOT met'} here: least "
                f"zeta {z:.2%} ({label})")
    return txt


def write_calibrated(path: str | Path, res: FitResult, base_file=None, base_overrides=None,
                     command: str = "") -> Path:
    """Write the calibrated file atomically (validated before it replaces anything).

    Parameters
    ----------
    path : str or Path
        The file written (parent directories made).
    res : FitResult
    base_file, base_overrides, command
        As :func:`calibrated_text`.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    rsra_common.config.ConfigError
        The text does not round-trip through the plant's parameter validation (nothing is
        written), or the base file cannot be read.
    """
    import os
    import tempfile
    import yaml
    from rsra_sim.blade_element.params import params_from_dict, model_file_omega
    text, _ = calibrated_text(res, base_file, base_overrides, command)
    params_from_dict(yaml.safe_load(text), model_file_omega(), source=str(path))   # round trip
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".fit_plant.", suffix=".yaml")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def report_dict(res: FitResult) -> dict:
    """The fit as plain data (JSON): paths, parameters, correlations, checks.

    Parameters
    ----------
    res : FitResult

    Returns
    -------
    dict
        ``target``, ``bounds``, costs, ``paths`` / ``paths_start`` (:func:`acceptance` rows
        with magnitudes and phases [deg]), ``parameters``, ``correlation``, ``checks``,
        ``calibration``, ``path_summary``, ``at_bound_text``, ``physical``, ``robust``.
    """
    def path_rows(H):
        return [{"output": o, "input": i, "kind": k, "ok": ok, "ratio": r, "dphase_deg": dp,
                 "fitted": [abs(H[PATH_OUTPUTS.index(o), PATH_INPUTS.index(i)]),
                            math.degrees(np.angle(H[PATH_OUTPUTS.index(o), PATH_INPUTS.index(i)]))],
                 "target": [abs(res.Ht[PATH_OUTPUTS.index(o), PATH_INPUTS.index(i)]),
                            math.degrees(np.angle(res.Ht[PATH_OUTPUTS.index(o), PATH_INPUTS.index(i)]))]}
                for (o, i, k, ok, r, dp) in acceptance(H, res.Ht)]
    return {"target": res.target_file, "bounds": res.bounds.path, "cost_start": res.cost_start,
            "cost": res.cost, "evaluations": res.n_eval, "message": res.message,
            "paths": path_rows(res.best.H), "paths_start": path_rows(res.start.H),
            "parameters": {p.name: {"key": p.key, "start": res.start.values[p.name],
                                    "value": res.best.values[p.name],
                                    "sigma": res.sigma.get(p.name), "lower": p.lower,
                                    "upper": p.upper, "at_bound": res.at_bound.get(p.name, ""),
                                    "fit": p.fit, "source": p.source,
                                    "provisional": p.provisional}
                           for p in res.bounds.parameters},
            "correlation": {"names": [p.name for p in res.bounds.fitted],
                            "matrix": np.nan_to_num(res.correlation).tolist()},
            "checks": {k: {"value": v["value"], "ok": v["ok"]} for k, v in res.best.checks.items()},
            "calibration": calibration_line(res.bounds, res.best),
            "path_summary": path_summary(acceptance(res.best.H, res.Ht)),
            "at_bound_text": at_bound_text(res.bounds, res.best.values, res.best.checks),
            "physical": dict(res.best.physical),
            "robust": {k: {"zeta": z, "s": [r.real, r.imag]} for k, (z, r) in res.best.robust.items()}}
