"""The bounds file of ``rsra fit-plant`` (``config/fit_plant_bounds.yaml``): read and
validated, every bound with its source (:class:`~.fit_plant_types.FitBounds`)."""
from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

from rsra_common.config import ConfigError, load_yaml

from .fit_plant_types import KNOWN, KNOWN_CONSTRAINTS, FitBounds, FitParameter

__all__ = ["load_bounds"]


def _num(d, k, where):
    v = d.get(k)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"{where}.{k}", f"expected a finite number, got {v!r}")
    return float(v)


def load_bounds(path: str | Path) -> FitBounds:
    """Read and validate a bounds file of ``rsra fit-plant``.

    Parameters
    ----------
    path : str or Path
        The YAML file: ``parameters`` (name -> ``lower``, ``upper``, ``source``, optional
        ``scale``, ``fit``, ``confidence``, ``provisional``, ``note``), optional
        ``constraints``, ``objective`` (``phase_weight``, ``closed_loop``) and
        ``trim_speed_kt`` [kt].

    Returns
    -------
    FitBounds
        The parameters in file order, the constraints, and the objective's settings.

    Raises
    ------
    ConfigError
        Naming the bad key and the file: not a mapping; an unknown key, parameter or
        constraint; no parameters; a bound not a finite number, empty or inverted
        (upper <= lower); a scale not 'linear'/'log' or a log bound <= 0; no ``source``;
        ``fit`` not a bool; two parameters setting the same blade_element.yaml key;
        ``phase_weight`` <= 0; or a bad ``closed_loop``
        (:func:`.fit_plant_robust.parse_robust_loop`).
    """
    path = Path(path)
    d = load_yaml(path)
    if not isinstance(d, Mapping):
        raise ConfigError("", "expected a mapping", str(path))
    extra = set(d) - {"parameters", "constraints", "objective", "trim_speed_kt"}
    if extra:
        raise ConfigError(sorted(extra)[0], "unknown key", str(path))
    ps = d.get("parameters")
    if not isinstance(ps, Mapping) or not ps:
        raise ConfigError("parameters", "expected a non-empty mapping name -> bounds", str(path))
    out = []
    for name, spec in ps.items():
        w = f"parameters.{name}"
        if name not in KNOWN:
            raise ConfigError(w, f"unknown parameter (known: {', '.join(KNOWN)})", str(path))
        if not isinstance(spec, Mapping):
            raise ConfigError(w, "expected a mapping {lower, upper, source, ...}", str(path))
        bad = set(spec) - {"lower", "upper", "scale", "fit", "source", "confidence", "provisional",
                           "note"}
        if bad:
            raise ConfigError(f"{w}.{sorted(bad)[0]}", "unknown key", str(path))
        try:
            lo, hi = _num(spec, "lower", w), _num(spec, "upper", w)
        except ConfigError as exc:
            raise ConfigError(exc.field, exc.reason, str(path)) from None
        if not hi > lo:
            raise ConfigError(f"{w}.upper", f"empty or inverted bound [{lo:g}, {hi:g}]: upper "
                              "must exceed lower", str(path))
        scale = spec.get("scale", "linear")
        if scale not in ("linear", "log"):
            raise ConfigError(f"{w}.scale", "expected 'linear' or 'log'", str(path))
        if scale == "log" and lo <= 0:
            raise ConfigError(f"{w}.lower", "a log-scaled bound must be > 0", str(path))
        src = spec.get("source")
        if not isinstance(src, str) or not src.strip():
            raise ConfigError(f"{w}.source", "every bound needs its source", str(path))
        fit = spec.get("fit", True)
        if not isinstance(fit, bool):
            raise ConfigError(f"{w}.fit", "expected true or false", str(path))
        out.append(FitParameter(name, KNOWN[name][0], KNOWN[name][1], lo, hi, scale, fit,
                                src.strip(), str(spec.get("confidence", "")),
                                bool(spec.get("provisional", False))))
    keys: dict = {}
    for fp in out:
        if fp.key in keys:
            raise ConfigError(f"parameters.{fp.name}", f"sets {fp.key} like parameters."
                              f"{keys[fp.key]}: name one of them", str(path))
        keys[fp.key] = fp.name
    cons = {}
    for name, spec in (d.get("constraints") or {}).items():
        w = f"constraints.{name}"
        if name not in KNOWN_CONSTRAINTS:
            raise ConfigError(w, f"unknown constraint (known: {', '.join(KNOWN_CONSTRAINTS)})",
                              str(path))
        lo, hi = _num(spec, "lower", w), _num(spec, "upper", w)
        if not hi > lo:
            raise ConfigError(f"{w}.upper", "empty or inverted bound", str(path))
        cons[name] = (lo, hi, str(spec.get("source", "")))
    obj = d.get("objective") or {}
    bad = set(obj) - {"phase_weight", "closed_loop"}
    if bad:
        raise ConfigError(f"objective.{sorted(bad)[0]}", "unknown key", str(path))
    pw = float(obj.get("phase_weight", 2.0))
    if not pw > 0:
        raise ConfigError("objective.phase_weight", "must be > 0", str(path))
    from .fit_plant_robust import parse_robust_loop
    cl = parse_robust_loop(obj.get("closed_loop"), "objective.closed_loop", str(path))
    return FitBounds(tuple(out), cons, str(path), pw, float(d.get("trim_speed_kt", 0.0)), cl)
