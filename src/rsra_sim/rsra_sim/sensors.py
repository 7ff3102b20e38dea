"""Sensor models: the fuselage state sensors (rate gyros, attitude, velocity) and the blade
flap sensing path (blade angles from all N MBC coordinates, blade noise, MBC recomputed). The
accelerometers are :mod:`rsra_sim.accelerometer`.

All randomness comes from one ``numpy.random.Generator(PCG64(seed))`` owned by the caller, so a
seed fixes the streams.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rsra_common.interfaces import FUSELAGE_FIELDS
from rsra_common.model import RotorcraftModel

from .accelerometer import AccelerometerSpec
from .sensor_kernels import blade_sensing, fuselage_sensing, warm_up

__all__ = ["SensorSpec", "SensorModel", "encoder_azimuth"]


def encoder_azimuth(psi: float, counts_per_rev: int) -> float:
    """The azimuth an encoder of ``counts_per_rev`` counts reports for ``psi``.

    Parameters
    ----------
    psi : float
        True azimuth [rad].
    counts_per_rev : int
        Encoder counts per revolution; <= 0 means an exact azimuth.

    Returns
    -------
    float
        The centre of the count ``psi`` is in [rad] (``psi`` itself for 0 counts); not
        wrapped.
    """
    if counts_per_rev <= 0:
        return psi
    q = 2.0 * math.pi / counts_per_rev
    return (math.floor(psi / q) + 0.5) * q


@dataclass(frozen=True)
class SensorSpec:
    """All sensor settings (0 = off), in the channel units.

    Attributes
    ----------
    truth_points : int
        M, samples per step of the truth channel (>= 8).
    accelerometer : AccelerometerSpec
    fuselage_noise_std : tuple of 9 floats, in FUSELAGE_FIELDS order (per-sample std)
    blade_flap_noise_std_rad : float
    blade_flap_rate_noise_std_rad_s : float
    azimuth_counts_per_rev : int
        The rotor azimuth encoder's counts per revolution (0: the exact azimuth). RotorState's
        azimuth, which the azimuth-domain filters, the HHC and the MBC transform of the blade
        angles use, is the centre of the count the blade-1 azimuth is in.
    """

    truth_points: int = 8
    accelerometer: AccelerometerSpec = AccelerometerSpec()
    fuselage_noise_std: tuple[float, ...] = (0.0,) * 9
    blade_flap_noise_std_rad: float = 0.0
    blade_flap_rate_noise_std_rad_s: float = 0.0
    azimuth_counts_per_rev: int = 0


class SensorModel:
    """Preallocated sensor path for one plant.

    :meth:`measure` overwrites the arrays :attr:`fuselage` (9,), :attr:`blade_flap` (N,),
    :attr:`blade_flap_rate` (N,), :attr:`mbc` (N,) and :attr:`mbc_rate` (N,).

    Parameters
    ----------
    model : RotorcraftModel
        Gives the indices of the fuselage states.
    spec : SensorSpec
    n_blades : int
        N.

    Raises
    ------
    KeyError
        If the model lacks a fuselage state of ``FUSELAGE_FIELDS`` (psi excepted).
    """

    def __init__(self, model: RotorcraftModel, spec: SensorSpec, n_blades: int):
        warm_up()
        self.spec = spec
        n = self.n_blades = int(n_blades)
        self._if = np.array([model.state_index(c) for c in FUSELAGE_FIELDS[:-1]])
        self._fn = np.asarray(spec.fuselage_noise_std, float)
        self._fus_noisy = bool(np.any(self._fn > 0))
        self.fuselage = np.zeros(9)
        self.blade_flap = np.zeros(n)
        self.blade_flap_rate = np.zeros(n)
        self.mbc = np.zeros(n)
        self.mbc_rate = np.zeros(n)
        w = np.full(n, 2.0 / n)        # L^-1 = diag(w) L^T (the columns of L are orthogonal)
        w[0] = 1.0 / n
        if n % 2 == 0:
            w[-1] = 1.0 / n
        self._winv = w
        self._L = np.zeros((n, n))
        self._dL = np.zeros((n, n))
        self._tmp = np.zeros(n)
        # One noise block per step, drawn in the order fuselage (9), blade flap (N), blade
        # flap rate (N), skipping the parts that are off.
        sb, sr = spec.blade_flap_noise_std_rad, spec.blade_flap_rate_noise_std_rad_s
        scale = [self._fn if self._fus_noisy else np.zeros(0),
                 np.full(n, sb) if sb > 0 else np.zeros(0),
                 np.full(n, sr) if sr > 0 else np.zeros(0)]
        self._noise_scale = np.concatenate(scale)
        self._noise = np.zeros(self._noise_scale.size)
        # offsets of the parts in the block (-1: that part is off)
        i9 = 9 if self._fus_noisy else 0
        ib = i9 + (n if sb > 0 else 0)
        self._at_f = 0 if self._fus_noisy else -1
        self._at_b = i9 if sb > 0 else -1
        self._at_r = ib if sr > 0 else -1

    def measure(self, x: np.ndarray, yaw: float, mbc_true: np.ndarray,
                mbc_rate_true: np.ndarray, psi1: float, omega: float,
                rng: np.random.Generator) -> None:
        """Fill the sensor arrays for one step.

        One block of noise is drawn in the order fuselage (9), blade flap (N), blade flap
        rate (N), each part only when its noise is on.

        Parameters
        ----------
        x : ndarray, shape (n,)
            Model state.
        yaw : float
            psi [rad].
        mbc_true, mbc_rate_true : ndarray, shape (N,)
            All MBC coordinates and rates [rad, rad/s].
        psi1 : float
            Blade-1 azimuth [rad].
        omega : float
            Rotor speed [rad/s].
        rng : numpy.random.Generator
        """
        if self._noise.size:
            rng.standard_normal(out=self._noise)
            self._noise *= self._noise_scale
        fuselage_sensing(x, self._if, yaw, self._noise, self._at_f, self.fuselage)
        blade_sensing(psi1, omega, mbc_true, mbc_rate_true, self._noise, self._at_b,
                      self._at_r, self._winv, self._L, self._dL, self._tmp,
                      self.blade_flap, self.blade_flap_rate, self.mbc, self.mbc_rate)
