"""Gray-box calibration of the blade-element plant to a target linear model ("model
renovation", Tischler & Remple, *Aircraft and Rotorcraft System Identification*, ch. 14).

The blade-element plant's uncertain PHYSICAL parameters (lag damper, nominal Lock number,
flap frequency, swashplate phase, hub position, fuselage inertias, blade mass distribution,
...) are adjusted inside bounds that each carry a source (``config/fit_plant_bounds.yaml``)
so that the plant's N/rev transfer matrix matches the target's (the paper's F, G by
default). Pure numpy/scipy (plus the plant, ``rsra_sim``); reports and the calibrated file:
:mod:`.fit_plant_report`; the CLI: :mod:`rsra_tools.commands.fit_plant`.

Transfer matrix (per rad of input, at omega = N Omega [rad/s])
    inputs  B1s, theta_C, A1s
    outputs w_dot [ft/s^2], p_dot, q_dot [rad/s^2], beta_0, beta_1c, beta_1s [rad]
    H = C (j omega I - A)^-1 B with the derivative outputs j omega x: for the target from
    (F, G); for the plant from its FULL azimuth-averaged MBC linearisation about its trim
    (lag, higher flap coordinates and inflow kept; :func:`rsra_sim.linearise.linearise_plant`).

Objective (least squares on residuals)
    dominant paths (A1s, B1s -> p_dot, q_dot; theta_C -> w_dot; the flapping responses):
        ln(|H|/|H_t|) and w_phase * angle(H / H_t)  (phase weighted most, w_phase = 2 by
        default: it decides whether a loop attenuates);
    cross paths (every other): ln((|H| + eps D)/(|H_t| + eps D)), eps = -30 dB, D the target's
        dominant magnitude of that output (a path far below its output's dominant path counts
        as the floor), and w_phase min(1, |H_t| / D) angle(H / H_t);
    the robust closed loop (``objective.closed_loop``, :mod:`.fit_plant_robust`: the scenario's
    gains + SAS on the plant's linearisation and its perturbed cases): ``weight * max(0,
    min_damping - zeta_min)`` per case; physical constraints the box bounds cannot state (blade
    weight, inertia triangle inequality): 100 per unit of normalised violation, zero inside (a
    penalty: the report accepts 0.1 % of the range at an active constraint).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from rsra_common.config import ConfigError, load_yaml

if TYPE_CHECKING:
    from rsra_sim.blade_element.trim import TrimResult
    from rsra_tools.runs.scenario import Scenario

    from .fit_plant_robust import LoopCase, RobustLoopSpec

__all__ = ["FitParameter", "FitBounds", "FitError", "FitResult", "Evaluation", "PATH_INPUTS",
           "PATH_OUTPUTS", "DOMINANT", "load_bounds", "target_transfer", "PlantEvaluator",
           "fit_plant", "physical_checks", "path_residuals", "evaluation_result",
           "RELATIVE", "at_bound", "all_cases"]

from .fit_plant_types import (CROSS_FLOOR_DB, CROSS_NAMED, DOMINANT, KNOWN,  # noqa: F401
                               KNOWN_CONSTRAINTS, PATH_INPUTS, PATH_OUTPUTS, RELATIVE,
                               Evaluation, FitBounds, FitError, FitParameter, FitResult,
                               at_bound)
from .fit_plant_bounds import load_bounds  # noqa: F401

_OUT_STATE = {"w_dot": ("w", True), "p_dot": ("p", True), "q_dot": ("q", True),
              "beta_0": ("beta_0", False), "beta_1c": ("beta_1c", False),
              "beta_1s": ("beta_1s", False)}
_INERTIA = {"Ixx", "Iyy", "Izz", "Ixz", "Ixz_fraction"}        # do not change the hover trim (no rates)


def target_transfer(model, n_per_rev: int | None = None) -> np.ndarray:
    """(6, 3) complex N/rev transfer matrix of a linear model (PATH_OUTPUTS x PATH_INPUTS).

    Parameters
    ----------
    model : rsra_common.model.Model
        The target: F, G, state and control names, ``omega`` [rad/s], ``n_blades``.
    n_per_rev : int, optional
        The harmonic N, evaluated at ``N omega`` (default ``n_blades``).

    Raises
    ------
    ConfigError
        A missing state or control, or F, G shapes that do not match the states.
    """
    names = list(model.state_names)
    for o in PATH_OUTPUTS:
        if _OUT_STATE[o][0] not in names:
            raise ConfigError("state_names", f"the target has no state {_OUT_STATE[o][0]!r} "
                              f"(needs {', '.join(s for s, _ in _OUT_STATE.values())})")
    cols = []
    for i in PATH_INPUTS:
        if i not in model.control_names:
            raise ConfigError("control_names", f"the target has no control {i!r}")
        cols.append(list(model.control_names).index(i))
    F, G = np.asarray(model.F, float), np.asarray(model.G, float)
    if F.shape != (len(names), len(names)) or G.shape[0] != len(names):
        raise ConfigError("F", f"shape {F.shape} / G {G.shape} do not match {len(names)} states")
    w = (n_per_rev or model.n_blades) * model.omega
    return _transfer(F, G[:, cols], names, w)


def _transfer(A, B, names, w):
    X = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
    H = np.empty((len(PATH_OUTPUTS), B.shape[1]), complex)
    for k, o in enumerate(PATH_OUTPUTS):
        s, der = _OUT_STATE[o]
        H[k] = X[list(names).index(s)] * (1j * w if der else 1.0)
    return H


def _trim_key(values: Mapping[str, float]) -> tuple[tuple[str, float], ...]:
    """What a hover trim depends on: every value but the fuselage inertias."""
    return tuple(sorted((k, round(float(v), 12)) for k, v in values.items()
                        if k not in _INERTIA))


def _nested(base: Mapping, flat: Mapping) -> dict:
    """``base`` deep-merged with the dotted keys of ``flat`` (key -> value)."""
    from rsra_common.config import deep_merge
    over: dict = {}
    for key, v in flat.items():
        node = over
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = float(v)
    return deep_merge(dict(base), over)


class PlantEvaluator:
    """Trim + full linearisation + N/rev transfer matrix of the plant for parameter values.

    Trims are warm-started from the last one; inertia-only changes reuse it (the hover trim
    holds the fuselage at zero rates, where its inertia does not enter)."""

    def __init__(self, bounds: FitBounds, base_file: str | None = None,
                 base_overrides: Mapping | None = None, n_psi: int = 20):
        from rsra_common.model import load_model
        from rsra_common.paths import config_path
        self.bounds = bounds
        self.base_file = base_file or None
        self.base_overrides = dict(base_overrides or {})
        self.n_psi = int(n_psi)
        self.model, _ = load_model(config_path("rsra_hover_model.yaml"))
        self._trim: TrimResult | None = None
        self._trim_key: tuple[tuple[str, float], ...] | None = None
        self.n_eval = 0
        self._scenario: Scenario | None = None
        self.cases: list[LoopCase] = []    # the perturbed plants of the robust loop
        #: case label -> (trim key, its plant's last trim)
        self._case_trims: dict[str, tuple[tuple[tuple[str, float], ...], TrimResult]] = {}
        if bounds.closed_loop_scenario:
            import dataclasses
            from rsra_tools.runs.scenario import load_scenario
            sc = load_scenario(bounds.closed_loop_scenario)
            st = dataclasses.replace(sc.simulator_settings, plant="blade_element")
            self._scenario = dataclasses.replace(sc, simulator_settings=st)

    def physical(self, values: Mapping) -> dict:
        """blade_element.yaml key -> physical value of ``values`` (name -> value); a relative
        parameter (:data:`RELATIVE`) is multiplied by its reference computed for this
        candidate (the critical lag damping of its blade, its Izz)."""
        from rsra_sim.blade_element.params import load_blade_element_params
        out = {KNOWN[n][0]: float(v) for n, v in values.items() if n not in RELATIVE}
        if "Ixz_fraction" in values:
            izz = out.get(KNOWN["Izz"][0], self._base_key(KNOWN["Izz"][0]))
            out[KNOWN["Ixz_fraction"][0]] = float(values["Ixz_fraction"]) * izz
        if "lag_damper_fraction" in values:
            p = load_blade_element_params(self.base_file, overrides=_nested(self.base_overrides,
                                                                            out))
            out[KNOWN["lag_damper_fraction"][0]] = (float(values["lag_damper_fraction"])
                                                    * p.lag_critical_damping)
        return out

    def overrides(self, values: Mapping) -> dict:
        """The blade_element.yaml overrides (nested mapping) of parameter values."""
        return _nested(self.base_overrides, self.physical(values))

    def _base_data(self) -> dict:
        from rsra_common.config import deep_merge
        from rsra_common.paths import config_path
        return deep_merge(load_yaml(self.base_file or config_path("blade_element.yaml")),
                          self.base_overrides)

    def _base_key(self, key: str) -> float:
        node: Any = self._base_data()      # the parsed YAML tree
        for part in key.split("."):
            node = node[part]
        return float(node)

    def base_values(self) -> dict:
        """The base file's value of every bounds-file parameter (a relative one as the
        fraction of its reference in the base file)."""
        from rsra_sim.blade_element.params import load_blade_element_params
        base = load_blade_element_params(self.base_file, overrides=self.base_overrides)
        out = {}
        for p in self.bounds.parameters:
            if p.name == "lag_damper_fraction":
                out[p.name] = base.lag_damper / base.lag_critical_damping
            elif p.name == "Ixz_fraction":
                out[p.name] = base.inertia[3] / base.inertia[2]
            else:
                out[p.name] = self._base_key(p.key)
        return out

    def evaluate(self, values: Mapping) -> Evaluation:
        """Trim, linearisation and transfer matrix at ``values`` (and the robust cases, if any).

        Parameters
        ----------
        values : mapping of str to float

        Raises
        ------
        FitError
            ``'trim'`` when the plant (or a case's plant) does not trim.
        """
        self.n_eval += 1
        phys = self.physical(values)
        key = _trim_key(values)
        reuse = self._trim if (self._trim is not None and key == self._trim_key) else None
        params, tr, lin = self._linearised(phys, self._trim, reuse, values)
        self._trim, self._trim_key = tr, key
        w = params.n_blades * params.omega
        H = _transfer(lin.A, lin.B[:, [0, 1, 2]], lin.names, w)
        ev = Evaluation(dict(values), H, lin, tr, params, physical=phys)
        ev.checks = physical_checks(ev, self.bounds, hub_force=False)
        if self._scenario is not None:
            ev.closed_loop = self._loop(lin, params)
            self.add_robust(ev)
        return ev

    def _linearised(self, phys: Mapping, initial, reuse, values: Mapping):
        """(params, trim, full MBC linearisation) of the plant with keys ``phys``; the trim
        ``reuse`` as it is, or one warm-started from ``initial``."""
        from rsra_sim.blade_element.params import TrimError, load_blade_element_params
        from rsra_sim.blade_element.plant import BladeElementPlant
        from rsra_sim.blade_element.trim import trim
        from rsra_sim.linearise import (AtTime, blade_element_layout, blade_element_state_names,
                                        linearise_plant, state_names_mbc)
        params = load_blade_element_params(self.base_file,
                                           overrides=_nested(self.base_overrides, phys))
        tr = reuse
        if tr is None:
            try:
                tr = trim(params, self.bounds.speed_kt, initial=initial)
            except TrimError as exc:
                txt = ", ".join(f"{k} = {v:.6g}" for k, v in values.items())
                raise FitError("trim", f"the plant does not trim at {txt}: {exc}") from None
        plant = BladeElementPlant(params, self.model, trim_result=tr)
        lay = blade_element_layout(params.n_blades, params.lag_enabled)
        _, _, info = linearise_plant(AtTime(plant), tr.y0, tr.controls, float(params.omega),
                                     params.n_blades, self.model.state_names, layout=lay,
                                     n_psi=self.n_psi, psi0=plant.psi0)
        lin = info["full"]
        lin.names = state_names_mbc(lin.A.shape[0], lay, blade_element_state_names(
            params.n_blades, params.lag_enabled))
        return params, tr, lin

    def _loop(self, lin, params):
        """The scenario's discrete closed loop on a linearisation."""
        from rsra_sim.discrete_model import discrete_loop_model
        from rsra_tools.stability.closed_loop import closed_loop
        sc = self._scenario
        if sc is None:
            raise FitError("closed_loop", "the bounds have no robust closed loop")
        Ad, Bd, _ = discrete_loop_model(lin.A, lin.B, lin.names, self.model.state_names,
                                        1.0 / sc.step_rate_hz)
        return closed_loop(sc, loop_model=(Ad, Bd, params.omega))

    def cases_all(self, ev: Evaluation) -> list:
        """Every case of the robust set at ``ev`` (:func:`all_cases`)."""
        return all_cases(self, ev)

    def robust_spec(self) -> RobustLoopSpec:
        """The bounds' robust closed-loop constraint (FitError 'closed_loop' if none)."""
        spec = self.bounds.closed_loop
        if spec is None:
            raise FitError("closed_loop", "the bounds have no robust closed loop")
        return spec

    def add_robust(self, ev: Evaluation) -> None:
        """Fill ``ev.robust`` (label -> (zeta_min, root)): the nominal loop and the cases not in it.

        Parameters
        ----------
        ev : Evaluation

        Raises
        ------
        FitError
            'closed_loop' when the bounds have none; 'trim' when a case's plant does not trim.
        """
        from .fit_plant_robust import case_overrides, loop_damping
        spec = self.robust_spec()
        if "nominal" not in ev.robust:
            ev.robust["nominal"] = loop_damping(ev.closed_loop, spec.min_frequency)
        for case in self.cases:
            if not case.signs or case.label in ev.robust:
                continue
            phys = case_overrides(spec, case, ev.physical, ev.params)
            # the case's own last trim: reused after an inertia-only change (hover: no
            # rates), else the warm start (a nearby point: a step of the fit's Jacobian)
            tkey = _trim_key(ev.values)
            last = self._case_trims.get(case.label)
            reuse = last[1] if last is not None and last[0] == tkey else None
            params, tr, lin = self._linearised(phys, last[1] if last else ev.trim, reuse,
                                               ev.values)
            self._case_trims[case.label] = (tkey, tr)
            ev.robust[case.label] = loop_damping(self._loop(lin, params), spec.min_frequency)


def path_residuals(H: np.ndarray, Ht: np.ndarray, phase_weight: float) -> np.ndarray:
    """The objective's residuals (see the module docstring), 2 per path: shape (36,).

    Parameters
    ----------
    H, Ht : ndarray, shape (6, 3), complex
        The plant's and the target's transfer matrices.
    phase_weight : float
    """
    eps = 10 ** (CROSS_FLOOR_DB / 20)
    r = []
    for i, o in enumerate(PATH_OUTPUTS):
        D = max(abs(Ht[i, j]) for j, inp in enumerate(PATH_INPUTS) if (o, inp) in DOMINANT)
        for j, inp in enumerate(PATH_INPUTS):
            ph = float(np.angle(H[i, j] / Ht[i, j])) if abs(H[i, j]) > 0 else math.pi
            if (o, inp) in DOMINANT:
                r += [math.log(max(abs(H[i, j]), 1e-300) / abs(Ht[i, j])), phase_weight * ph]
            else:
                r += [math.log((abs(H[i, j]) + eps * D) / (abs(Ht[i, j]) + eps * D)),
                      phase_weight * min(1.0, abs(Ht[i, j]) / D) * ph]
    return np.array(r)


def fit_plant(target_model, bounds: FitBounds, *, target_file: str = "", base_file=None,
              base_overrides=None, max_nfev: int = 60, n_psi: int = 20, start=None,
              log=None, checkpoint=None, stages: int = 2) -> FitResult:
    """Calibrate the fitted parameters of ``bounds`` to the target's N/rev transfer matrix.

    scipy least_squares (trf, box bounds in unit coordinates). A robust loop's cases are an
    active set: the nominal loop and at most :data:`MAX_CARRIED` cases within 0.02 of
    ``min_damping`` are carried; a violated case not carried joins for another stage.

    Parameters
    ----------
    target_model, bounds, target_file
        The target model (F, G), the FitBounds, the target's path (recorded in the result).
    base_file, base_overrides : str and mapping, optional
    max_nfev, n_psi, stages : int
        Evaluations per stage; linearisation azimuths; at most this many stages.
    start : mapping, optional
        Name -> start value (default the base file's), clipped into the bounds.
    log : callable, optional
    checkpoint : str or path, optional
        Where the best point so far is written (JSON) after each improvement.

    Raises
    ------
    FitError
        A trim failure inside the fit (``key`` 'trim').
    ConfigError
        A bad target, a fixed parameter outside its bound, or no fitted parameter.
    """
    from scipy.optimize import least_squares
    Ht = target_transfer(target_model)
    evaluator = PlantEvaluator(bounds, base_file, base_overrides, n_psi)
    base = _start_values(evaluator, bounds, start)
    fitted = bounds.fitted
    z = np.array([p.to_unit(base[p.name]) for p in fitted])
    best_seen = {"cost": math.inf}

    def values_of(z):
        v = dict(base)
        for p, zi in zip(fitted, z):
            v[p.name] = p.from_unit(zi)
        return v
    cache: dict = {}

    def run(z):
        key = tuple(np.round(z, 12))
        if key not in cache:
            ev = evaluator.evaluate(values_of(z))
            res = np.concatenate([path_residuals(ev.H, Ht, bounds.phase_weight),
                                  constraint_residuals(ev, bounds)])
            cache.clear()
            cache[key] = (ev, res)
            cost = 0.5 * float(res @ res)
            if cost < best_seen["cost"]:
                best_seen["cost"] = cost
                _write_checkpoint(checkpoint, ev.values, cost)
            if log:
                zt = (f", zeta_min {min(v[0] for v in ev.robust.values()):.4f}"
                      if ev.robust else "")
                log(f"  eval {evaluator.n_eval:3d}: cost {cost:.5f}{zt}")
        return cache[key]
    ev0 = select_cases(evaluator, values_of(z), log)
    cache.clear()
    ev0, r0 = run(z)
    sol = None
    for stage in range(max(1, stages)):
        sol = least_squares(lambda z: run(z)[1], z, bounds=(0.0, 1.0), method="trf",
                            diff_step=1e-3, x_scale=1.0, max_nfev=max_nfev, xtol=1e-6,
                            ftol=1e-8)
        z = sol.x
        if bounds.closed_loop is None or not add_violated(evaluator, values_of(z), log):
            break
        cache.clear()
    if sol is None:     # stages >= 1: least_squares ran at least once
        raise FitError("fit", "no least-squares stage ran")
    best, rb = run(z)
    if bounds.closed_loop is not None:
        best = full_robust(evaluator, best)
    for e in (ev0, best):
        e.checks = physical_checks(e, bounds)
    sig, corr, at = _uncertainty(sol, rb, fitted)
    return FitResult(bounds, target_file, Ht, ev0, best, 0.5 * float(r0 @ r0),
                     0.5 * float(rb @ rb), sig, corr, at, evaluator.n_eval, str(sol.message))


def evaluation_result(target_model, bounds: FitBounds, *, target_file: str = "",
                      base_file=None, start=None, n_psi: int = 20,
                      sigma: Mapping | None = None) -> FitResult:
    """The plant at the base file's values (or ``start``) as a FitResult without a fit.

    What ``--evaluate`` reports (start = best); every robust case evaluated; raises as fit_plant.

    Parameters
    ----------
    target_model, bounds, target_file, base_file, start, n_psi
        As :func:`fit_plant`.
    sigma : mapping, optional
        The 1-sigma of the fit that found ``start`` (kept in the report; else NaN).
    """
    Ht = target_transfer(target_model)
    evaluator = PlantEvaluator(bounds, base_file, None, n_psi)
    values = _start_values(evaluator, bounds, start)
    ev = evaluator.evaluate(values)
    if bounds.closed_loop is not None:
        ev = full_robust(evaluator, ev)
    ev.checks = physical_checks(ev, bounds)
    r = np.concatenate([path_residuals(ev.H, Ht, bounds.phase_weight),
                        constraint_residuals(ev, bounds)])
    n = len(bounds.fitted)
    cost = 0.5 * float(r @ r)
    return FitResult(bounds, target_file, Ht, ev, ev, cost, cost,
                     {p.name: float((sigma or {}).get(p.name, math.nan)) for p in bounds.fitted},
                     np.full((n, n), np.nan), bound_flags(bounds, values), evaluator.n_eval,
                     "evaluated (no fit)")


def _start_values(evaluator: PlantEvaluator, bounds: FitBounds, start) -> dict:
    """The base file's values (updated by ``start``), fitted ones clipped into their bounds;
    ConfigError for a fixed one outside its bound or no fitted parameter."""
    base = evaluator.base_values()
    if start:
        base.update({k: float(v) for k, v in start.items() if k in base})
    for p in bounds.parameters:
        if not p.lower <= base[p.name] <= p.upper:
            if p.fit:
                base[p.name] = min(p.upper, max(p.lower, base[p.name]))
            else:
                raise ConfigError(f"parameters.{p.name}", f"fixed at {base[p.name]:g}, outside "
                                  f"its bound [{p.lower:g}, {p.upper:g}]", bounds.path)
    if not bounds.fitted:
        raise ConfigError("parameters", "no parameter has fit: true", bounds.path)
    return base


def _write_checkpoint(path, values: Mapping, cost: float) -> None:
    if path:
        import json
        Path(path).write_text(json.dumps({"cost": cost, "values": dict(values)}, indent=1))


def _uncertainty(sol, rb, fitted) -> tuple:
    """(sigma name -> 1-sigma [unit], correlation, at_bound name -> 'lower'|'upper'|'') from
    the Gauss-Newton Hessian of the path residuals (the constraint rows are not data)."""
    n_path = 2 * len(PATH_OUTPUTS) * len(PATH_INPUTS)
    J = sol.jac[:n_path]
    m, n = J.shape
    s2 = float(rb[:n_path] @ rb[:n_path]) / max(1, m - n)
    try:
        Cz = np.linalg.pinv(J.T @ J) * s2
    except np.linalg.LinAlgError:
        Cz = np.full((n, n), np.nan)
    sig, at = {}, {}
    dphys = np.array([(p.from_unit(min(1, zi + 1e-4)) - p.from_unit(max(0, zi - 1e-4))) /
                      (min(1, zi + 1e-4) - max(0, zi - 1e-4)) for p, zi in zip(fitted, sol.x)])
    sd = np.sqrt(np.clip(np.diag(Cz), 0, None))
    for k, p in enumerate(fitted):
        sig[p.name] = float(sd[k] * abs(dphys[k]))
        at[p.name] = at_bound(sol.x[k])
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = Cz / np.outer(sd, sd)
    return sig, corr, at


# the checks and reports, re-exported for the CLI and tests
from .fit_plant_cases import (MAX_CARRIED, add_violated, all_cases,  # noqa: E402,F401
                              full_robust, select_cases)
from .fit_plant_checks import constraint_residuals, physical_checks  # noqa: E402,F401
from .fit_plant_report import (acceptance, at_bound_text, bound_flags,  # noqa: E402,F401
                               calibrated_text, calibration_line, checks_table,
                               parameter_table, path_summary, path_table, report_dict,
                               robust_table, write_calibrated)
