"""Sensor models: the fuselage state sensors (rate gyros, attitude, velocity) and the blade
flap sensing path (blade angles from all N MBC coordinates, blade noise, MBC recomputed). The
accelerometers are :mod:`rsra_sim.accelerometer`.

All randomness comes from one ``numpy.random.Generator(PCG64(seed))`` owned by the caller, so a
seed fixes the streams.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsra_common.interfaces import FUSELAGE_FIELDS
from rsra_common.model import RotorcraftModel

from .accelerometer import AccelerometerSpec

__all__ = ["SensorSpec", "SensorModel"]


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
    """

    truth_points: int = 8
    accelerometer: AccelerometerSpec = AccelerometerSpec()
    fuselage_noise_std: tuple = (0.0,) * 9
    blade_flap_noise_std_rad: float = 0.0
    blade_flap_rate_noise_std_rad_s: float = 0.0


class SensorModel:
    """Preallocated sensor path for one plant.

    ``measure(...)`` overwrites the arrays ``fuselage`` (9,), ``blade_flap`` (N,),
    ``blade_flap_rate`` (N,), ``mbc`` (N,), ``mbc_rate`` (N,).
    """

    def __init__(self, model: RotorcraftModel, spec: SensorSpec, n_blades: int):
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
        # MBC matrix pieces. One cos() call per step gives L and dL/dpsi: the sin columns are
        # cos(x - pi/2) and dL is h cos(x + pi/2) (the derivative shifts the phase by pi/2).
        K = (n - 1) // 2
        h2 = np.repeat(np.arange(1, K + 1, dtype=float), 2)               # (2K,) h per column
        off = np.tile([0.0, -0.5 * np.pi], K)                             # cos, sin columns
        blade_off = 2.0 * np.pi * np.arange(n) / n
        self._h3 = np.broadcast_to(h2, (2, n, 2 * K)).copy()
        self._base3 = np.empty((2, n, 2 * K))
        self._base3[0] = np.outer(blade_off, h2) + off
        self._base3[1] = self._base3[0] + 0.5 * np.pi
        self._ang = np.empty((2, n, 2 * K))
        self._K = K
        self._L = np.zeros((n, n))
        self._L[:, 0] = 1.0
        if n % 2 == 0:
            self._L[:, -1] = (-1.0) ** np.arange(1, n + 1)
        self._dL = np.zeros((n, n))
        w = np.full(n, 2.0 / n)
        w[0] = 1.0 / n
        if n % 2 == 0:
            w[-1] = 1.0 / n
        self._winv = w[:, None]
        self._Linv = np.zeros((n, n))
        self._tmp = np.zeros(n)
        self._noise9 = np.zeros(9)
        self._noiseN = np.zeros(n)

    def _matrices(self, psi1: float) -> None:
        K2 = 2 * self._K
        ang = self._ang
        np.multiply(self._h3, psi1, out=ang)
        ang += self._base3
        np.cos(ang, out=ang)
        self._L[:, 1:K2 + 1] = ang[0]
        np.multiply(ang[1], self._h3[0], out=self._dL[:, 1:K2 + 1])
        np.multiply(self._winv, self._L.T, out=self._Linv)

    def measure(self, x: np.ndarray, yaw: float, mbc_true: np.ndarray,
                mbc_rate_true: np.ndarray, psi1: float, omega: float,
                rng: np.random.Generator) -> None:
        """Fill the sensor arrays.

        Parameters
        ----------
        x : ndarray, shape (n,)
            Model state.
        yaw : float
            psi [rad].
        mbc_true, mbc_rate_true : ndarray, shape (N,)
            All MBC coordinates and rates [rad, rad/s].
        psi1 : float
            Blade-1 azimuth [rad].  omega : rotor speed [rad/s].
        rng : numpy.random.Generator
        """
        f = self.fuselage
        x.take(self._if, out=f[:8])
        f[8] = yaw
        if self._fus_noisy:
            rng.standard_normal(out=self._noise9)
            self._noise9 *= self._fn
            f += self._noise9
        # blade sensing path: blade = L mbc; blade' = L mbc' + Omega dL mbc
        self._matrices(psi1)
        np.dot(self._L, mbc_true, out=self.blade_flap)
        np.dot(self._L, mbc_rate_true, out=self.blade_flap_rate)
        np.dot(self._dL, mbc_true, out=self._tmp)
        self._tmp *= omega
        self.blade_flap_rate += self._tmp
        sb, sr = self.spec.blade_flap_noise_std_rad, self.spec.blade_flap_rate_noise_std_rad_s
        if sb > 0:
            rng.standard_normal(out=self._noiseN)
            self._noiseN *= sb
            self.blade_flap += self._noiseN
        if sr > 0:
            rng.standard_normal(out=self._noiseN)
            self._noiseN *= sr
            self.blade_flap_rate += self._noiseN
        # what the aircraft computes from its blade sensors
        np.dot(self._Linv, self.blade_flap, out=self.mbc)
        np.dot(self._dL, self.mbc, out=self._tmp)
        self._tmp *= -omega
        self._tmp += self.blade_flap_rate
        np.dot(self._Linv, self._tmp, out=self.mbc_rate)
