"""``rsra identify BAG [--out MODEL.yaml] [--json] [--method auto|discrete|mean] [--template MODEL]``.

Least-squares fit of the 14-state model ``x' = F x + G u`` from a recorded run with excitation
(make one with ``rsra run --scenario hover_identification --inproc``), see
:mod:`rsra_tools.studies.identification`. States: FuselageState (u..theta) and the RotorState MBC
coordinates beta_0, beta_1c, beta_1s and their rates at t_k; input: the applied swashplate
command held over the step; airloads: harmonics of the recorded blade-1 azimuth. The written
model has the schema of ``config/rsra_hover_model.yaml`` (names, units and design section from
``--template``), so ``rsra design MODEL.yaml`` runs on it.

A run without enough excitation is refused (exit 2): the rows that are unidentifiable, with the
rank and condition number of their regressors, and the directions that were not excited.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from rsra_common import interfaces
from rsra_common.config import ConfigError

EXIT_BAD_INPUT = 2

__all__ = ["add_arguments", "run", "run_arrays", "identify_bag"]


def add_arguments(parser) -> None:
    """Add the ``rsra identify`` arguments to ``parser``.

    Arguments: ``bag`` (rosbag2 MCAP directory of an excited run, ``RUN/bag``), ``--out
    MODEL.yaml``, ``--json``, ``--method {auto,discrete,mean}`` (default auto: discrete if the
    data obey it to rounding, else mean), ``--truth-location X Y Z`` (the truth point from the
    c.g. [ft, body axes], so its u, v, w step means are used too), ``--template MODEL`` (names,
    units, design section; default ``config/rsra_hover_model.yaml``), ``--harmonics H`` (airload
    regressors h = 1..H; default 12, 0: none), ``--max-condition C`` (refuse rows above it;
    default 1e6), ``--name`` (default ``identified``), ``--structure MODEL.yaml`` (fit only that
    model's nonzero F, G entries per row; implies ``--method mean``), ``--plots DIR``
    (``ident_inputs.png``, ``ident_fit.png``).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("bag", help="rosbag2 MCAP directory of an excited run (RUN/bag)")
    parser.add_argument("--out", metavar="MODEL.yaml", help="write the identified model here")
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")
    parser.add_argument("--method", choices=("auto", "discrete", "mean"), default="auto",
                        help="discrete: ZOH-exact fit + matrix logarithm; mean: mean-over-step "
                             "relation with a trapezoid state mean (robust to sensor noise); "
                             "auto (default): discrete if the data obey it to rounding, else mean")
    parser.add_argument("--truth-location", type=float, nargs=3, metavar=("X", "Y", "Z"),
                        help="position of the truth topic's point (its frame_id) from the c.g. "
                             "[ft, body axes]: lets its u, v, w step means be used too (p, q, r "
                             "are used always; a frame_id 'cg' needs no location)")
    parser.add_argument("--template", metavar="MODEL",
                        help="model file giving state/control names, units and the design "
                             "section (default config/rsra_hover_model.yaml)")
    parser.add_argument("--harmonics", type=int, default=12, metavar="H",
                        help="airload regressors cos/sin(h psi) for h = 1..H (default 12; 0: none)")
    parser.add_argument("--max-condition", type=float, default=1e6, metavar="C",
                        help="refuse rows whose column-scaled regressors have a larger condition "
                             "number (default 1e6)")
    parser.add_argument("--name", default="identified", help="model name (default identified)")
    parser.add_argument("--structure", metavar="MODEL.yaml",
                        help="fit only the nonzero entries of this model's F, G in each row "
                             "(per-row regressor subsets, the paper's ref. 12 practice; implies "
                             "--method mean)")
    parser.add_argument("--plots", metavar="DIR",
                        help="write ident_inputs.png (input PSD) and ident_fit.png here")


def _by_step(td, name: str) -> dict:
    """step -> message index; a repeated step (a lockstep graph may republish step 0 while its
    peers finish discovery) keeps its first message, as the graph-vs-in-process test compares."""
    steps = np.asarray(td["step"], dtype=np.int64)
    out: dict = {}
    for i, s in enumerate(steps.tolist()):
        out.setdefault(int(s), i)
    return out


def truth_at_cg(mean: np.ndarray, location) -> dict:
    """Step-mean derivatives at the c.g. from the truth topic's ``mean`` (K, 6) in ACCEL_FIELDS
    order at ``location`` (x, y, z) [ft] from the c.g. (None: rotational rows only).

    The point's body-axis velocity is ``v_P = v + omega x r``, so (exactly, for the step means)
    ``mean(v_dot) = mean(v_P_dot) - mean(omega_dot) x r``.
    """
    m = np.asarray(mean, float)
    out = {"p": m[:, 3], "q": m[:, 4], "r": m[:, 5]}
    if location is not None:
        x, y, z = location
        pd, qd, rd = m[:, 3], m[:, 4], m[:, 5]
        out["u"] = m[:, 0] - (qd * z - rd * y)
        out["v"] = m[:, 1] - (rd * x - pd * z)
        out["w"] = m[:, 2] - (pd * y - qd * x)
    return out


def run_arrays(run, model, truth_location=None):
    """The identification arrays of a run, on its longest run of steps present in all topics.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
        With FuselageState, RotorState and the applied command (the truth topic optional).
    model : rsra_common.model.RotorcraftModel
        The template: its ``state_names`` order the state columns.
    truth_location : sequence of 3 float, optional
        The truth point (x, y, z) from the c.g. [ft]; a truth ``frame_id`` ``cg`` needs none.
        Without it only the truth's p, q, r means are used.

    Returns
    -------
    tuple
        ``(x (K, n_states), u (K, 4) [rad], azimuth (K,) [rad], dt [s], omega [rad/s],
        n_blades, truth, notes)``: ``truth`` maps state -> step-mean derivative at the c.g.
        (None without a truth topic covering every step); ``notes`` a list of str.

    Raises
    ------
    rsra_tools.bag.read.BagError
        If a needed topic is missing, fewer than two steps are common to them, the rotor has
        fewer than 3 blades, or the RotorState stamps do not increase.
    ConfigError
        If a template state is not recorded in a run.
    """
    from rsra_tools.bag.read import BagError
    need = (interfaces.FUSELAGE_STATE, interfaces.ROTOR_STATE, interfaces.CMD_APPLIED)
    missing = [t for t in need if t not in run.topics]
    if missing:
        raise BagError("bag lacks " + ", ".join(missing) + " (identification needs the states "
                       "and the applied command)")
    fus, rot, cmd = (run.topics[t] for t in need)
    truth = run.topics.get(interfaces.TRUTH)
    maps = [_by_step(fus, "FuselageState"), _by_step(rot, "RotorState"),
            _by_step(cmd, "applied command")]
    common = sorted(set(maps[0]).intersection(*maps[1:]))
    if len(common) < 2:
        raise BagError("fewer than two steps common to the state and command topics")
    c = np.asarray(common)
    breaks = np.flatnonzero(np.diff(c) != 1)
    edges = np.r_[0, breaks + 1, c.size]
    j = int(np.argmax(np.diff(edges)))
    seg = c[edges[j]:edges[j + 1]]
    notes = []
    if breaks.size:
        notes.append(f"steps not contiguous ({breaks.size} gaps): using the longest run, "
                     f"steps {seg[0]}..{seg[-1]}")
    fi = np.array([maps[0][s] for s in seg])
    ri = np.array([maps[1][s] for s in seg])
    ci = np.array([maps[2][s] for s in seg])
    N = int(rot["n_blades"][0])
    if N < 3:
        raise BagError(f"rotor with {N} blades has no beta_1c/beta_1s")
    fx = {name: fus[name][fi] for name in interfaces.FUSELAGE_MODEL_FIELDS}
    mbc, rate = rot["mbc"][ri], rot["mbc_rate"][ri]
    cols = dict(fx, beta_0=mbc[:, 0], beta_1c=mbc[:, 1], beta_1s=mbc[:, 2],
                beta_0_dot=rate[:, 0], beta_1c_dot=rate[:, 1], beta_1s_dot=rate[:, 2])
    try:
        x = np.column_stack([cols[s] for s in model.state_names])
    except KeyError as exc:
        raise ConfigError("--template", f"state {exc.args[0]!r} is not recorded in a run") from None
    u = np.column_stack([cmd[f][ci] for f in interfaces.COMMAND_FIELDS])
    t = rot.t[ri]
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        raise BagError("RotorState stamps do not increase")
    omega = float(np.mean(rot["omega"][ri]))
    truth_d = None
    if truth is not None and len(truth):
        tm = _by_step(truth, "truth")
        if all(s in tm for s in seg):
            ti = np.array([tm[s] for s in seg])
            frame = getattr(getattr(truth.first, "header", None), "frame_id", "")
            loc = truth_location
            if loc is None and frame == "cg":
                loc = (0.0, 0.0, 0.0)
            truth_d = truth_at_cg(np.asarray(truth["mean"])[ti], loc)
            if loc is None:
                notes.append(f"truth topic at '{frame}' without --truth-location: its p, q, r "
                             "means are used, its u, v, w (at that point) are not")
        else:
            notes.append("truth topic does not cover every step: not used")
    return x, u, rot["azimuth"][ri], dt, omega, N, truth_d, notes


def identify_bag(bag, method: str = "auto", template: str | None = None,
                 harmonics: int = 12, max_condition: float = 1e6, name: str = "identified",
                 truth_location=None, structure: str | None = None):
    """Read ``bag`` and identify F, G.

    Parameters
    ----------
    bag : str or Path
        rosbag2 directory (or ``.mcap``) with FuselageState, RotorState, the applied command.
    method : {'auto', 'discrete', 'mean'}
        Fit (:func:`rsra_tools.studies.identification.identify`).
    template : str, optional
        Model file for names, units, design; default ``config/rsra_hover_model.yaml``.
    harmonics : int
        Airload regressors cos/sin(h psi) for h = 1..``harmonics``.
    max_condition : float
        Rows whose scaled regressors have a larger condition number are refused.
    name : str
        Name of the identified model.
    truth_location : sequence of 3 float, optional
        See :func:`run_arrays`.
    structure : str, optional
        A model file whose nonzero F, G pattern gives each row's free entries (forces the
        mean fit).

    Returns
    -------
    tuple
        ``(IdentResult, RotorcraftModel, design dict of the template, notes)``.

    Raises
    ------
    ConfigError
        For ``structure`` with ``method='discrete'`` or with other states or controls than the
        template, a model file that does not load, or from :func:`run_arrays`.
    rsra_tools.bag.read.BagError
        If the bag cannot be read or lacks what :func:`run_arrays` needs.
    rsra_tools.studies.identification.IdentificationError
        If rows are not identifiable (the run did not excite them).
    """
    from rsra_common.model import RotorcraftModel, load_model
    from rsra_common.model_write import template_design
    from rsra_common.paths import config_dir
    from rsra_tools.bag.read import read_run
    from rsra_tools.studies.identification import identify
    template = template or str(config_dir() / "rsra_hover_model.yaml")
    tmodel, _ = load_model(template)
    run = read_run(bag, topics=[interfaces.FUSELAGE_STATE, interfaces.ROTOR_STATE, interfaces.CMD_APPLIED, interfaces.TRUTH],
                   required=(interfaces.FUSELAGE_STATE, interfaces.ROTOR_STATE, interfaces.CMD_APPLIED))
    mask = None
    if structure is not None:
        if method == "discrete":
            raise ConfigError("--structure", "needs the mean fit (--method mean or auto): the "
                                             "discrete model's Ad is full whatever F's pattern")
        smodel, _ = load_model(structure)
        if smodel.state_names != tmodel.state_names or smodel.control_names != tmodel.control_names:
            raise ConfigError("--structure", f"{structure} has other states/controls than the template")
        mask = np.hstack([smodel.F != 0, smodel.G != 0])
        method = "mean"
    x, u, psi, dt, omega, N, truth, notes = run_arrays(run, tmodel, truth_location)
    notes = list(run.warnings) + notes
    res = identify(x, u, psi, dt, tmodel.state_names, tmodel.control_names,
                   harmonics=range(1, harmonics + 1), method=method, truth=truth,
                   structure=mask, max_condition=max_condition)
    if truth is not None and res.method == "discrete":
        notes.append("truth topic present but not needed: the discrete fit uses the states only")
    model = RotorcraftModel(
        name=name, F=res.F, G=res.G, state_names=tmodel.state_names,
        control_names=tmodel.control_names, state_units=tmodel.state_units,
        control_units=tmodel.control_units, n_blades=N, omega=omega,
        description=f"identified by rsra identify ({method}) from {bag}")
    res.inputs = u
    return res, model, template_design(template), notes + res.notes


def _nreg(res) -> str:
    n = sorted({r.n_regressors for r in res.rows if r.kind == "dynamic"})
    return str(n[0]) if len(n) == 1 else f"{n[0]}-{n[-1]}"


def format_report(res, model, notes) -> str:
    names = list(res.state_names) + list(res.control_names)
    lines = [f"Identified {model.name}: N = {model.n_blades}, Omega = {model.omega:.4g} rad/s, "
             f"dt = {res.dt * 1e3:.3g} ms, {res.n_samples} step pairs, method {res.method}",
             f"Derivative source: {res.derivative_source}",
             f"Regressors per dynamic row: {_nreg(res)} (states, controls, constant, airload "
             f"harmonics 1..{max(res.harmonics, default=0)}); all regressors: condition number "
             f"{res.condition:.3g}", ""]
    lines.append(f"{'row':>13} {'kind':>9} {'R^2':>12} {'resid rms/s':>12} {'nreg':>4} {'cond':>9}  "
                 "largest entries (+- standard error)")
    FG = np.hstack([res.F, res.G])
    SE = np.hstack([res.F_se, res.G_se])
    for i, r in enumerate(res.rows):
        big = np.argsort(-np.abs(FG[i]))[:3]
        ents = "  ".join(f"{names[j]} {FG[i, j]:.4g}+-{SE[i, j]:.1g}" for j in big if FG[i, j] != 0)
        r2 = f"{r.r2:.8f}" if np.isfinite(r.r2) else "-"
        rr = f"{r.residual_rms:.3g}" if np.isfinite(r.residual_rms) else "-"
        lines.append(f"{r.state + chr(39):>13} {r.kind:>9} {r2:>12} {rr:>12} {r.n_regressors:>4} "
                     f"{r.condition:9.3g}  {ents}")
    for n in notes:
        lines.append(f"note: {n}")
    return "\n".join(lines)


def run(args) -> int:
    """``rsra identify BAG``: identify the fuselage-rotor model F, G from a recorded run.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, or :data:`EXIT_BAD_INPUT` (2) for a bag or option refused, rows
        the run did not excite (named), or an ``--out`` that cannot be written.
    """
    from rsra_tools.bag.read import BagError
    from rsra_tools.studies.identification import IdentificationError
    try:
        res, model, design, notes = identify_bag(args.bag, args.method, args.template,
                                                 args.harmonics, args.max_condition, args.name,
                                                 args.truth_location, args.structure)
    except IdentificationError as exc:
        if args.json:
            json.dump({"identifiable": False, "error": str(exc), "rows": exc.rows,
                       "directions": exc.directions}, sys.stdout)
            sys.stdout.write("\n")
        print(f"rsra identify: {exc}\nno model written", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (BagError, ConfigError) as exc:
        print(f"rsra identify: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.out:
        from rsra_common.model_write import write_model
        header = (f"Identified by: rsra identify {args.bag} --method {args.method} "
                  f"(fit used: {res.method})\n"
                  f"{res.n_samples} step pairs, dt = {res.dt:g} s, condition number "
                  f"{res.condition:.3g}. Per-row R^2 of the state increment:\n"
                  + "\n".join(f"  {r.state}_dot: {r.r2:.8f}" for r in res.rows
                              if r.kind == "dynamic"))
        try:
            write_model(args.out, model, design, header)
        except OSError as exc:
            print(f"rsra identify: --out {args.out}: {exc.strerror or exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    plots = []
    if args.plots:
        from rsra_tools.studies.ident_plots import write_ident_plots
        plots = [str(p) for p in write_ident_plots(res, res.inputs, model.omega, args.plots)]
    if args.json:
        d = res.to_dict()
        d["plots"] = plots
        d.update(identifiable=True, model_file=args.out, omega_rad_s=model.omega,
                 n_blades=model.n_blades, notes=notes)
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(format_report(res, model, notes))
        for p in plots:
            print(f"wrote {p}")
        if args.out:
            print(f"wrote {Path(args.out)}")
    return 0
