"""The loads that drive the elastic fuselage, as each plant can give them.

The forcing of :mod:`rsra_sim.elastic_fuselage` is ``f = [F_hub (3), M_hub (3), F_tr (3)]``
in body axes [lb, ft lb]: the force and moment (about the hub) that the rotor puts on the
airframe at the hub, and the tail rotor's force at the tail rotor. Each source gives them at
the start and at the end of a step under the command held over it.

Blade-element plant (:class:`BladeElementLoads`): the kernel's hub-load diagnostics (``aux``
``Fx_rotor .. N_rotor``: the sum of the blades' aerodynamic, gravity and blade-motion
inertial loads, moments about the c.g.) and the tail-rotor thrust ``T_tail`` along body y.
They leave out the rotor's inertia under the fuselage's own acceleration; that part is added
as the rotor's mass at the hub, ``-N m_blade (a_cg + omega_dot x r_hub)`` (the blades' first
and second moments about the hub in that reaction are left out). The moment is moved to the
hub: ``M_hub = M_cg - r_hub x F``. At the start the plant's own derivative at the step start
gives them; at the end one more evaluation of the kernel's derivative (its cost: 1 in
``4 substeps + 2`` of the step's).

Linear plant (:class:`LinearPlantLoads`): the paper's 14-state model has no hub loads; its
perturbation accelerations are all rotor-driven (the airload exosystem and the flap states
act through the rotor rows of F and G). The equivalent hub load is the one that gives the
fuselage its rigid acceleration: ``F = m_f a_cg``, ``M_cg = J_f omega_dot``, moved to the
hub, with the fuselage mass and inertia of config/blade_element.yaml (the same aircraft);
no tail-rotor force (the linear model does not separate it).
"""
from __future__ import annotations

import numpy as np

from .plant import BODY_VELOCITY_NAMES, LinearPlant

__all__ = ["BladeElementLoads", "LinearPlantLoads", "loads_for", "moment_to_hub"]


def moment_to_hub(force: np.ndarray, moment_cg: np.ndarray, r_hub: np.ndarray) -> np.ndarray:
    """``M_cg - r_hub x F`` (3,): the moment about the hub of a load given about the c.g.

    Parameters
    ----------
    force : ndarray (3,)
        Force [lb], body axes.
    moment_cg : ndarray (3,)
        Its moment about the c.g. [ft lb].
    r_hub : ndarray (3,)
        Hub from the c.g. [ft].

    Returns
    -------
    ndarray (3,)
        Moment about the hub [ft lb].
    """
    return moment_cg - np.cross(r_hub, force)


class BladeElementLoads:
    """Hub and tail-rotor loads of a :class:`~rsra_sim.blade_element.plant.BladeElementPlant`.

    Parameters
    ----------
    plant : BladeElementPlant
    """

    def __init__(self, plant):
        from .blade_element import kernel as K
        self._K = K
        self.plant = plant
        pr = plant.params
        self.r_hub = np.asarray(pr.hub, float)
        self.m_rotor = pr.n_blades * pr.m_blade
        self._aux = np.zeros(K.NAUX)
        self._dy = np.zeros(plant.ny)
        self._W = np.zeros(K.scratch_size(plant.n_blades))
        self._bdd = np.zeros(1)
        self._x14 = np.zeros(14)
        self._s = np.zeros((3, plant.n_blades))

    def _loads(self, aux: np.ndarray, acc: np.ndarray, out: np.ndarray) -> np.ndarray:
        F = aux[0:3]
        out[3:6] = moment_to_hub(F, aux[3:6], self.r_hub)
        out[0:3] = F - self.m_rotor * (acc[0:3] + np.cross(acc[3:6], self.r_hub))
        out[6:9] = (0.0, aux[8], 0.0)
        return out

    def start(self, out: np.ndarray) -> np.ndarray:
        """Loads at the start of the step just taken (9,), from the plant's step.

        Parameters
        ----------
        out : ndarray (9,)
            Filled and returned: F_hub [lb], M_hub [ft lb], F_tr [lb].

        Returns
        -------
        ndarray (9,)
            ``out``.
        """
        p = self.plant
        return self._loads(p._aux, p._samples[0, :6], out)

    def end(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Loads at the end of the step just taken under its held command (9,).

        Parameters
        ----------
        u : ndarray
            That command (unused: the plant already holds it).
        out : ndarray (9,)
            Filled and returned: F_hub [lb], M_hub [ft lb], F_tr [lb].

        Returns
        -------
        ndarray (9,)
            ``out``.
        """
        p = self.plant
        # through the kernel's state_derivative, the entry the plant itself calls from
        # Python: calling the kernel's derivative directly would compile it as an entry of
        # its own and change the plant step's last bits (fastmath) in the same process
        self._K.state_derivative(p.step_index * p.dt, p.azimuth, p._y, p._uc, p.P, p.seg,
                                 p.harm, self._bdd, self._dy, self._aux, self._W, p._ref,
                                 p._mbc_ref, self._x14, self._s[0], self._s[1], self._s[2])
        return self._loads(self._aux, self._dy[:6], out)

    def before_step(self, u: np.ndarray) -> None:
        """Nothing: the start loads come out of the step itself.

        Parameters
        ----------
        u : ndarray
            The command about to be applied (unused).
        """

    def initial(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Loads now, before any step, with the command ``u`` (the trim at reset).

        Parameters
        ----------
        u : ndarray (m,)
            Command [rad] added to the plant's ``u_trim`` and set as its held command.
        out : ndarray (9,)
            Filled and returned: F_hub [lb], M_hub [ft lb], F_tr [lb].

        Returns
        -------
        ndarray (9,)
            ``out``.
        """
        p = self.plant
        p._uc[:] = p.u_trim + u
        return self.end(u, out)


class LinearPlantLoads:
    """Equivalent hub loads of a :class:`~rsra_sim.plant.LinearPlant` (module docstring).

    Parameters
    ----------
    plant : LinearPlant
    r_hub : array (3,)
        Hub from the c.g. [ft].
    """

    def __init__(self, plant: LinearPlant, r_hub):
        from .blade_element.params import load_blade_element_params
        pr = load_blade_element_params()
        self.plant = plant
        self.r_hub = np.asarray(r_hub, float)
        self.m = pr.mass_fuselage
        ixx, iyy, izz, ixz = pr.inertia
        self.J = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
        self._idx = np.array([plant.model.state_index(s) for s in BODY_VELOCITY_NAMES])
        self._xdot = np.zeros(plant.model.n_states)
        self._start = np.zeros(9)

    def _loads(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        a = self.plant.state_derivative(u, out=self._xdot)[self._idx]
        F = self.m * a[0:3]
        out[0:3] = F
        out[3:6] = moment_to_hub(F, self.J @ a[3:6], self.r_hub)
        out[6:9] = 0.0
        return out

    def before_step(self, u: np.ndarray) -> None:
        """Hold the loads at the step start with the command about to be applied.

        Parameters
        ----------
        u : ndarray (m,)
            That command [rad], as the plant's ``state_derivative`` takes it.
        """
        self._loads(u, self._start)

    def start(self, out: np.ndarray) -> np.ndarray:
        """Loads at the start of the step just taken (9,), held by :meth:`before_step`.

        Parameters
        ----------
        out : ndarray (9,)
            Filled and returned: F_hub [lb], M_hub [ft lb], F_tr [lb].

        Returns
        -------
        ndarray (9,)
            ``out``.
        """
        out[:] = self._start
        return out

    def end(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Loads at the end of the step just taken under its held command ``u`` (9,).

        Parameters
        ----------
        u : ndarray (m,)
            That command [rad], as the plant's ``state_derivative`` takes it.
        out : ndarray (9,)
            Filled and returned: F_hub [lb], M_hub [ft lb], F_tr [lb].

        Returns
        -------
        ndarray (9,)
            ``out``.
        """
        return self._loads(u, out)

    def initial(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Loads now, before any step, with the command ``u``.

        Parameters
        ----------
        u : ndarray (m,)
            The command [rad], as the plant's ``state_derivative`` takes it.
        out : ndarray (9,)
            Filled and returned: F_hub [lb], M_hub [ft lb], F_tr [lb].

        Returns
        -------
        ndarray (9,)
            ``out``.
        """
        return self._loads(u, out)


def loads_for(plant, r_hub):
    """The load source of ``plant`` (blade-element or linear).

    Parameters
    ----------
    plant : LinearPlant or BladeElementPlant
    r_hub : array (3,)
        Hub from the c.g. [ft] (linear plant only; the blade-element plant has its own).

    Returns
    -------
    LinearPlantLoads or BladeElementLoads

    Raises
    ------
    TypeError
        For a plant with no load source.
    """
    if isinstance(plant, LinearPlant):
        return LinearPlantLoads(plant, r_hub)
    if hasattr(plant, "params") and hasattr(plant, "_aux"):
        return BladeElementLoads(plant)
    raise TypeError(f"no fuselage load source for {type(plant).__name__}")
