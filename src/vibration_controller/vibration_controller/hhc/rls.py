"""Online identification of T: recursive least squares with forgetting (pure numpy)."""
from __future__ import annotations

import numpy as np

__all__ = ["RlsIdentifier"]


class RlsIdentifier:
    """Recursive least squares with forgetting for ``z = z0 + T u`` (one sample per update).

    The regressor is ``phi = [u; 1]`` (``2m + 1``), the parameter ``Theta = [T, z0]``
    (``2n x (2m + 1)``); all output rows share one covariance ``P``::

        g = P phi / (lambda + phi' P phi);  Theta += (z - Theta phi) g';
        P = (P - g phi' P) / lambda

    Parameters
    ----------
    T0 : ndarray (2n, 2m)    initial T
    z0 : ndarray (2n,)       initial z0
    forgetting : float       lambda in (0.5, 1]; memory ~ 1/(1 - lambda) updates. The
                             covariance trace is bounded by its initial value (no wind-up
                             when the harmonics stop moving).
    prior_u : float          [rad] harmonic amplitude at which one measurement weighs as
                             much as the prior T: ``P0 = diag(I / prior_u^2, 1)``
    """

    def __init__(self, T0, z0, forgetting: float, prior_u: float):
        self.Theta = np.hstack([np.asarray(T0, float), np.asarray(z0, float)[:, None]])
        nu = self.Theta.shape[1]
        self.P = np.diag([1.0 / prior_u ** 2] * (nu - 1) + [1.0])
        self._trace0 = float(np.trace(self.P))
        self.lam = float(forgetting)
        self._phi = np.zeros(nu)
        self.updates = 0

    @property
    def T(self) -> np.ndarray:
        """The current estimate of T, shape (2n, 2m) (a view of ``Theta``)."""
        return self.Theta[:, :-1]

    def update(self, u: np.ndarray, z: np.ndarray) -> None:
        """One RLS update with the sample ``(u, z)``.

        Parameters
        ----------
        u : ndarray, shape (2m,)
            The applied N/rev harmonics ``[u_c; u_s]`` [rad].
        z : ndarray, shape (2n,)
            The measured N/rev harmonics ``[z_c; z_s]`` of the channels.

        Notes
        -----
        Updates ``Theta`` and ``P`` in place; the covariance trace is then scaled back to at
        most its initial value.
        """
        phi = self._phi
        phi[:-1] = u
        phi[-1] = 1.0
        Pp = self.P @ phi
        g = Pp / (self.lam + phi @ Pp)
        self.Theta += np.outer(z - self.Theta @ phi, g)
        self.P = (self.P - np.outer(g, Pp)) / self.lam
        self.P = 0.5 * (self.P + self.P.T)
        # Bounded covariance: without excitation, forgetting would grow P by 1/lambda per
        # update (wind-up) and the next noisy sample would throw the estimate away.
        tr = float(np.trace(self.P))
        if tr > self._trace0:
            self.P *= self._trace0 / tr
        self.updates += 1

