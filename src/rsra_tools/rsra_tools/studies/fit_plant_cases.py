"""Which cases of the robust set a calibration-(b) fit carries (no rclpy).

Each case (a perturbed plant of :mod:`.fit_plant_robust`) costs a trim and a linearisation
per evaluation, so the fit carries only the least damped ones (:data:`MAX_CARRIED`) and
checks every case at each stage's end, adding those it violates.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Mapping

if TYPE_CHECKING:
    from .fit_plant import PlantEvaluator
    from .fit_plant_robust import LoopCase
    from .fit_plant_types import Evaluation

__all__ = ["all_cases", "full_robust", "select_cases", "add_violated", "MAX_CARRIED"]


def all_cases(evaluator: PlantEvaluator, ev: Evaluation) -> list[LoopCase]:
    """Every case of the robust set at ``ev``: one at a time and the corners.

    Parameters
    ----------
    evaluator : PlantEvaluator
        Its bounds hold the robust closed loop.
    ev : Evaluation
        The point; with ``corners: worst`` its one-at-a-time dampings choose the corners
        (evaluated into ``ev.robust`` if missing).

    Returns
    -------
    list of LoopCase

    Raises
    ------
    FitError
        'closed_loop' when the bounds have none; 'trim' when a case's plant does not trim.
    """
    from .fit_plant_robust import cases, worst_corner_cases
    spec = evaluator.robust_spec()
    base = cases(spec)
    if spec.corners != "worst":
        return base
    if any(c.label not in ev.robust for c in base):
        keep = evaluator.cases
        evaluator.cases = base
        evaluator.add_robust(ev)
        evaluator.cases = keep
    return base + worst_corner_cases(spec, {k: v[0] for k, v in ev.robust.items()})


def full_robust(evaluator: PlantEvaluator, ev: Evaluation) -> Evaluation:
    """``ev`` with ``robust`` holding every case of the set (``evaluator.cases`` restored).

    Parameters
    ----------
    evaluator : PlantEvaluator
        Its bounds hold the robust closed loop.
    ev : Evaluation
        The point; filled in place.

    Returns
    -------
    Evaluation
        ``ev`` itself.

    Raises
    ------
    FitError
        As :func:`all_cases`.
    """
    keep = evaluator.cases
    evaluator.cases = all_cases(evaluator, ev)
    evaluator.add_robust(ev)
    evaluator.cases = keep
    return ev


#: the robust cases a fit carries at most (the least damped): each costs a trim and a
#: linearisation per evaluation; the others are checked at each stage's end
MAX_CARRIED = 2


def select_cases(evaluator: PlantEvaluator, values: Mapping[str, float],
                 log: Callable[[str], object] | None) -> Evaluation | None:
    """Calibration (b): every case at the start point, and the fit's active set.

    Parameters
    ----------
    evaluator : PlantEvaluator
        Its ``cases`` become the carried set: at most :data:`MAX_CARRIED` of the cases
        within 0.02 of ``min_damping``, least damped first.
    values : mapping
        The start point (parameter name -> value).
    log : callable, optional
        Prints a progress line.

    Returns
    -------
    Evaluation or None
        The start point with every case; None when the bounds have no robust loop.
    """
    spec = evaluator.bounds.closed_loop
    if spec is None:
        return None
    ev = full_robust(evaluator, evaluator.evaluate(values))
    near = sorted((ev.robust[c.label][0], k, c) for k, c in enumerate(evaluator.cases_all(ev))
                  if ev.robust[c.label][0] < spec.min_damping + 0.02)
    evaluator.cases = [c for _, _, c in near[:MAX_CARRIED]]
    if log:
        log("  robust set at the start: " + "; ".join(
            f"{k} zeta {z:.4f}" for k, (z, _) in ev.robust.items()))
        log("  carried in the fit: nominal + " + ("; ".join(c.label for c in evaluator.cases)
                                                  or "none"))
    return ev


def add_violated(evaluator: PlantEvaluator, values: Mapping[str, float],
                 log: Callable[[str], object] | None) -> bool:
    """Evaluate every case at ``values``; add the violated ones not carried.

    Parameters
    ----------
    evaluator : PlantEvaluator
        Its ``cases`` grow by the cases damped below ``min_damping`` at ``values``.
    values : mapping
        The point (parameter name -> value).
    log : callable, optional
        Prints a progress line.

    Returns
    -------
    bool
        True if any case was added.

    Raises
    ------
    FitError
        'closed_loop' when the bounds have none.
    """
    spec = evaluator.robust_spec()
    ev = full_robust(evaluator, evaluator.evaluate(values))
    carried = {c.label for c in evaluator.cases}
    new = [c for c in evaluator.cases_all(ev) if c.label not in carried and
           ev.robust[c.label][0] < spec.min_damping]
    if new and log:
        log("  violated at the stage's end, added: " + ", ".join(c.label for c in new))
    evaluator.cases = list(evaluator.cases) + new
    return bool(new)
