"""Class mode shapes of the elastic fuselage, as written into ``config/fuselage_modes.yaml``.

The fuselage is idealised as a uniform free-free beam along the body x axis from the nose to
the tail-rotor end (bending in the vertical and lateral planes, St-Venant torsion), with the
stations and forcing points rigidly offset from the beam axis. Shapes are the classic
free-free beam functions ``cosh + cos - sigma (sinh + sin)`` (beta L = 4.7300, 7.8532) and the
free-free rod ``cos(pi xi)``, normalised to a unit nose displacement (torsion: 1 ft of lateral
motion 5 ft below the axis at the nose, i.e. 0.2 rad per unit q). Generalized masses are the
uniform beam's: ``m_f / 4`` in bending, ``I_xx / 2 / 25`` in torsion. The frequencies are
class values (the yaml says where from). ``python -m rsra_tools.studies.fuselage_shapes``
prints the shape block; nothing reads this module at run time.
"""
from __future__ import annotations

import numpy as np

__all__ = ["free_free_bending", "class_shapes"]

NOSE_X, TAIL_X = 25.0, -37.0          # ft from the c.g. (S-61 class: 72.6 ft overall with the
TORSION_RADIUS = 5.0                  # rotor; the fuselage ~ 62 ft nose to tail rotor)
STATIONS = {"pilot_seat": (20.0, 2.5, 1.5), "copilot_seat": (20.0, -2.5, 1.5),
            "cabin_floor_forward": (10.0, 0.0, 3.0), "cabin_floor_aft": (-8.0, 0.0, 3.0),
            "tail_gearbox": (-35.5, 0.0, -5.0)}
FORCING = {"hub": (0.751674, 0.0, -7.92772), "tail_rotor": (-36.5, 0.0, -5.0)}


def free_free_bending(beta_l: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The free-free beam bending mode and its slope at body stations, nose deflection 1.

    Parameters
    ----------
    beta_l : float
        The mode's ``beta L`` (4.7300 first, 7.8532 second); > 0.
    x : array_like
        Body x [ft] from the c.g. (nose ``NOSE_X``, tail ``TAIL_X``).

    Returns
    -------
    deflection : ndarray, shape of ``x``
        Per unit nose deflection.
    slope : ndarray, shape of ``x``
        ``d deflection / dx`` [1/ft].
    """
    L = NOSE_X - TAIL_X
    xi = (NOSE_X - np.asarray(x, float)) / L
    b = beta_l
    sig = (np.cosh(b) - np.cos(b)) / (np.sinh(b) - np.sin(b))
    phi = np.cosh(b * xi) + np.cos(b * xi) - sig * (np.sinh(b * xi) + np.sin(b * xi))
    dphi = b * (np.sinh(b * xi) - np.sin(b * xi) - sig * (np.cosh(b * xi) + np.cos(b * xi)))
    return phi / 2.0, -dphi / (2.0 * L)          # phi(0) = 2; dxi/dx = -1/L


def _point_motion(kind: str, beta_l: float, p: tuple) -> list[float]:
    """Translation (3) and rotation (3) per unit q at point p = (x, y, z)."""
    x, dy, dz = p
    if kind == "torsion":
        theta = np.cos(np.pi * (NOSE_X - x) / (NOSE_X - TAIL_X)) / TORSION_RADIUS
        rot = np.array([theta, 0.0, 0.0])
        trans = np.zeros(3)
    else:
        w, dw = free_free_bending(beta_l, np.array(x))
        if kind == "vertical":
            trans, rot = np.array([0.0, 0.0, w]), np.array([0.0, -dw, 0.0])
        else:
            trans, rot = np.array([0.0, w, 0.0]), np.array([0.0, 0.0, dw])
    trans = trans + np.cross(rot, np.array([0.0, dy, dz]))
    return [float(v) for v in np.concatenate([trans, rot])]


def class_shapes(kind: str, beta_l: float = 4.7300) -> dict:
    """Shape block of one mode kind: per point, its motion per unit modal coordinate.

    Parameters
    ----------
    kind : str
        ``'vertical'``, ``'lateral'`` (bending) or ``'torsion'`` (any other value is taken
        as lateral).
    beta_l : float
        The bending mode's ``beta L`` (unused for torsion).

    Returns
    -------
    dict
        Point name -> ``[x, y, z]`` translation [ft per unit q] for every station and the
        tail rotor; the hub has 6 entries (translation, then rotation [rad]).
    """
    out = {name: _point_motion(kind, beta_l, p)[:3] for name, p in STATIONS.items()}
    out["hub"] = _point_motion(kind, beta_l, FORCING["hub"])
    out["tail_rotor"] = _point_motion(kind, beta_l, FORCING["tail_rotor"])[:3]
    return out


def main() -> None:
    for kind, bl in (("vertical", 4.7300), ("lateral", 4.7300), ("torsion", 0.0),
                     ("vertical", 7.8532)):
        print(f"# {kind} beta L = {bl}")
        for name, v in class_shapes(kind, bl).items():
            print(f"      {name}: [{', '.join(f'{c:.4f}' for c in v)}]")


if __name__ == "__main__":
    main()
