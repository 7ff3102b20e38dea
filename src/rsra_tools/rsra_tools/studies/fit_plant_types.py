"""What the fit of ``rsra fit-plant`` and its reports share (:mod:`.fit_plant`,
:mod:`.fit_plant_report`): the transfer paths, the parameters a bounds file may name, the
bounds, an evaluation of the plant and the fit's result. A module of its own so that the
fit and its reports each import it, and neither imports the other to get it."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rsra_sim.blade_element.params import BladeElementParams
    from rsra_sim.blade_element.trim import TrimResult
    from rsra_sim.linearise import LinearisationResult
    from rsra_tools.stability.closed_loop import ClosedLoop

    from .fit_plant_robust import RobustLoopSpec

__all__ = ["PATH_INPUTS", "PATH_OUTPUTS", "DOMINANT", "CROSS_NAMED", "CROSS_FLOOR_DB", "KNOWN",
           "RELATIVE", "KNOWN_CONSTRAINTS", "FitError", "FitParameter", "FitBounds",
           "Evaluation", "FitResult", "at_bound"]

PATH_INPUTS = ("B1s", "theta_C", "A1s")
PATH_OUTPUTS = ("w_dot", "p_dot", "q_dot", "beta_0", "beta_1c", "beta_1s")
#: the dominant paths (output, input) of the acceptance; every other path is a cross path
DOMINANT = frozenset({("p_dot", "A1s"), ("p_dot", "B1s"), ("q_dot", "A1s"), ("q_dot", "B1s"),
                      ("w_dot", "theta_C"), ("beta_0", "theta_C"), ("beta_1c", "A1s"),
                      ("beta_1c", "B1s"), ("beta_1s", "A1s"), ("beta_1s", "B1s")})
#: named cross paths of the acceptance (checked: factor 3 or >= 30 dB below the dominant)
CROSS_NAMED = (("p_dot", "theta_C"), ("q_dot", "theta_C"), ("w_dot", "A1s"), ("w_dot", "B1s"))
CROSS_FLOOR_DB = -30.0
#: the parameters a bounds file may name: blade_element.yaml key and unit
KNOWN = {
    "lag_damper": ("rotor.lag.damper_ft_lb_s_rad", "ft lb s/rad"),
    "lock_number": ("rotor.lock_number", "-"),
    "flap_frequency": ("rotor.flap_frequency_per_rev", "/rev"),
    "swashplate_phase": ("rotor.swashplate_phase_rad", "rad"),
    "hub_z": ("rotor.hub_ft.z", "ft (down)"),
    "hub_x": ("rotor.hub_ft.x", "ft"),
    "Ixx": ("fuselage.inertia_slug_ft2.xx", "slug ft^2"),
    "Iyy": ("fuselage.inertia_slug_ft2.yy", "slug ft^2"),
    "Izz": ("fuselage.inertia_slug_ft2.zz", "slug ft^2"),
    "Ixz": ("fuselage.inertia_slug_ft2.xz", "slug ft^2"),
    "blade_mass_taper": ("rotor.blade_mass_taper", "-"),
    "lift_slope": ("airfoil.lift_slope_per_rad", "1/rad"),
    "root_cutout": ("rotor.root_cutout", "r/R"),
    "tip_loss_B": ("rotor.tip_loss_B", "-"),
    # stated as physics: computed per candidate from the blade or fuselage being fitted
    "lag_damper_fraction": ("rotor.lag.damper_ft_lb_s_rad", "of critical"),
    "Ixz_fraction": ("fuselage.inertia_slug_ft2.xz", "of Izz"),
}
#: the parameters given as a fraction of a reference computed per candidate (name -> what)
RELATIVE = {"lag_damper_fraction": "critical lag damping 2 I_beta nu_zeta Omega of the blade",
            "Ixz_fraction": "Izz of the candidate"}
KNOWN_CONSTRAINTS = {"blade_weight_lb"}


class FitError(RuntimeError):
    """A failure inside the fit that names its cause (``key``): e.g. ``trim``."""

    def __init__(self, key: str, reason: str):
        self.key, self.reason = key, reason
        super().__init__(f"{key}: {reason}")


@dataclass(frozen=True)
class FitParameter:
    """One calibrated parameter: ``key`` in blade_element.yaml, bounds [lower, upper] in its
    unit, ``scale`` 'linear' or 'log' (the optimiser's coordinate), whether it is fitted, and
    the source of the bounds."""

    name: str
    key: str
    unit: str
    lower: float
    upper: float
    scale: str
    fit: bool
    source: str
    confidence: str
    provisional: bool

    def to_unit(self, x: float) -> float:
        """Physical value -> optimiser coordinate: 0 at ``lower``, 1 at ``upper`` (linear or log).

        Parameters
        ----------
        x : float
            The value in the parameter's unit (> 0 on a log scale).

        Returns
        -------
        float
            Not clipped: outside [0, 1] for a value outside the bounds.

        Raises
        ------
        ValueError
            ``x <= 0`` on a log scale (``math.log``).
        """
        if self.scale == "log":
            return (math.log(x) - math.log(self.lower)) / (math.log(self.upper) - math.log(self.lower))
        return (x - self.lower) / (self.upper - self.lower)

    def from_unit(self, z: float) -> float:
        """Optimiser coordinate -> physical value, the coordinate first clipped into [0, 1].

        Parameters
        ----------
        z : float
            The unit coordinate.

        Returns
        -------
        float
            The value in the parameter's unit, in [lower, upper] (to rounding on a log scale).
        """
        z = min(1.0, max(0.0, float(z)))
        if self.scale == "log":
            return math.exp(math.log(self.lower) + z * (math.log(self.upper) - math.log(self.lower)))
        return self.lower + z * (self.upper - self.lower)


@dataclass(frozen=True)
class FitBounds:
    """A validated bounds file (:func:`.fit_plant_bounds.load_bounds`)."""
    parameters: tuple[FitParameter, ...]          # in file order
    constraints: dict[str, tuple[float, float, str]]   # name -> (lower, upper, source)
    path: str
    phase_weight: float
    speed_kt: float
    #: the robust closed-loop constraint (calibration b), or None (a: F, G only)
    closed_loop: RobustLoopSpec | None = None

    @property
    def fitted(self) -> list[FitParameter]:
        """The parameters with ``fit: true``, in file order."""
        return [p for p in self.parameters if p.fit]

    @property
    def closed_loop_scenario(self) -> str:
        """The scenario whose gains the robust constraint holds ('' = none)."""
        return self.closed_loop.scenario if self.closed_loop is not None else ""

    def without_closed_loop(self) -> "FitBounds":
        """Calibration (a): the same bounds, F, G only in the objective."""
        import dataclasses
        return dataclasses.replace(self, closed_loop=None)


@dataclass
class Evaluation:
    """The plant at one point of the fit: values, N/rev transfer H, linearisation, trim, checks."""
    values: dict[str, float]     # name -> physical value
    H: np.ndarray                # (6, 3)
    lin: LinearisationResult     # the full MBC model
    trim: TrimResult
    params: BladeElementParams
    #: check name -> {"value", "ok", "expect"} (:func:`.fit_plant_checks.physical_checks`)
    checks: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: the loop of bounds.closed_loop_scenario, if any
    closed_loop: ClosedLoop | None = None
    physical: dict[str, float] = field(default_factory=dict)   # blade_element.yaml key -> value
    #: case label -> (zeta_min, root s)
    robust: dict[str, tuple[float, complex]] = field(default_factory=dict)


@dataclass
class FitResult:
    """A fit's outcome: start and best evaluations, costs, 1-sigma, correlation, bound flags."""
    bounds: FitBounds
    target_file: str
    Ht: np.ndarray
    start: Evaluation
    best: Evaluation
    cost_start: float
    cost: float
    sigma: dict[str, float]       # name -> 1-sigma [unit] (Hessian J^T J, residual variance)
    correlation: np.ndarray       # (n_fit, n_fit)
    at_bound: dict[str, str]      # name -> 'lower' | 'upper' | ''
    n_eval: int
    message: str


def at_bound(z: float) -> str:
    """Which bound a unit coordinate is at (within 0.5 % of the range).

    Parameters
    ----------
    z : float
        The unit coordinate of a fitted parameter.

    Returns
    -------
    str
        ``'lower'`` (z < 0.005), ``'upper'`` (z > 0.995) or ``''``.
    """
    return "lower" if z < 5e-3 else ("upper" if z > 1 - 5e-3 else "")
