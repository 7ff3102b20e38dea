"""The plant's discrete linear loop model, cached (pure: no rclpy).

A bisection over a plant parameter needs the blade-element plant trimmed and linearised at
every trial value (about a second each). :func:`plant_loop_model` returns
``(Ad, Bd, omega, state_names)`` for :func:`rsra_tools.stability.closed_loop.closed_loop`'s
``loop_model``, kept in memory and on disk (``$RSRA_CACHE_DIR/loop_model``, default
``~/.cache/rsra``) under a hash of everything the linearisation reads: the merged
blade-element parameters, the model file, the plant's rotor speed, the step and the
linearisation's azimuth count. The linear plant needs no cache (``None``: ``closed_loop``
builds it).
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

__all__ = ["plant_loop_model", "cache_key", "cache_dir", "N_PSI", "trim_of", "nominal_trim"]

#: Azimuth samples of the averaged linearisation (rsra_sim.discrete_model.blade_element_loop_model)
N_PSI = 20
_MEMORY: dict[str, tuple] = {}


def cache_dir() -> Path:
    """Where the linearisations are cached: ``$RSRA_CACHE_DIR/loop_model`` (default
    ``~/.cache/rsra/loop_model``)."""
    d = os.environ.get("RSRA_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache",
                                                          "rsra")
    return Path(d) / "loop_model"


def cache_key(sc) -> str:
    """The content hash of what the blade-element linearisation of ``sc`` reads.

    Parameters
    ----------
    sc : Scenario
        The scenario: its blade-element values, model file text, ``omega_scale``, step rate
        and ``N_PSI`` are hashed.

    Returns
    -------
    str
        The first 20 hex digits of the SHA-256.

    Raises
    ------
    OSError
        The scenario's model file cannot be read.
    """
    from rsra_common.interfaces import period_ns
    from rsra_tools.stability.perturb import blade_element_values
    st = sc.simulator_settings
    key = {"blade": blade_element_values(sc), "model": Path(sc.model_file).read_text(),
           "omega_scale": st.omega_scale, "dt_ns": period_ns(sc.step_rate_hz),
           "n_psi": N_PSI, "v": 1}
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:20]


def plant_loop_model(sc, *, use_disk: bool = True, initial=None) -> tuple | None:
    """The discrete linear loop model of ``sc``'s blade-element plant, cached.

    About its trim at the step rate (``N_PSI`` azimuths averaged); kept in memory and, with
    ``use_disk``, in :func:`cache_dir` under :func:`cache_key`.

    Parameters
    ----------
    sc : Scenario
        The scenario whose plant is linearised.
    use_disk : bool
        Read and write the disk cache (the memory cache is always used).
    initial : TrimResult, optional
        A trim of a nearby plant (:func:`nominal_trim`) Newton starts from (a perturbed plant
        at speed then trims in a few iterations, not by continuation from hover).

    Returns
    -------
    tuple or None
        ``(Ad, Bd, omega [rad/s], state_names)`` with ``Ad`` (n, n), ``Bd`` (n, m); ``None``
        for the linear plant (``closed_loop`` builds that itself).

    Raises
    ------
    rsra_sim.blade_element.params.TrimError
        The changed plant does not trim.
    """
    if sc.simulator_settings.plant != "blade_element":
        return None
    key = cache_key(sc)
    if key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir() / f"{key}.npz"
    if use_disk and path.exists():
        z = np.load(path, allow_pickle=False)
        out = (z["Ad"], z["Bd"], float(z["omega"]), [str(s) for s in z["names"]])
        _MEMORY[key] = out
        return out
    from rsra_common.interfaces import period_ns
    from rsra_sim.discrete_model import blade_element_loop_model
    plant = _plant(sc, initial)
    Ad, Bd, names, _ = blade_element_loop_model(plant, period_ns(sc.step_rate_hz) * 1e-9,
                                                n_psi=N_PSI)
    out = (Ad, Bd, float(plant.omega), list(names))
    _MEMORY[key] = out
    if use_disk:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.parent / f".{key}.{os.getpid()}.npz"
        np.savez(tmp, Ad=Ad, Bd=Bd, omega=out[2], names=np.array(out[3]))
        os.replace(tmp, path)
    return out


def _plant(sc, initial=None):
    """The scenario's blade-element plant, trimmed from ``initial`` when given."""
    from rsra_sim.blade_element.params import load_blade_element_params
    from rsra_sim.blade_element.trim import trim
    from rsra_sim.simulation import make_plant
    st = sc.simulator_settings
    tr = None
    if initial is not None:
        params = load_blade_element_params(st.blade_element_file or None,
                                           model_omega=sc.model.omega * st.omega_scale,
                                           overrides=dict(st.blade_element_overrides or {}))
        tr = trim(params, params.trim_speed_kt, psi0=float(st.azimuth0_rad), initial=initial)
    plant = make_plant(sc.model, st, trim_result=tr)
    _TRIMS[cache_key(sc)] = plant.trim_result
    return plant


_TRIMS: dict = {}


def trim_of(sc, initial=None):
    """The trim of ``sc``'s blade-element plant (computed once per process per cache key).

    Parameters
    ----------
    sc : Scenario
        The scenario whose blade-element plant is trimmed.
    initial : TrimResult, optional
        A nearby plant's trim Newton starts from.

    Returns
    -------
    TrimResult
        The plant's trim.

    Raises
    ------
    rsra_sim.blade_element.params.TrimError
        The plant does not trim.
    """
    key = cache_key(sc)
    if key not in _TRIMS:
        _plant(sc, initial)
    return _TRIMS[key]


def nominal_trim(sc):
    """The trim of ``sc``'s own blade-element plant (computed once per process).

    Parameters
    ----------
    sc : Scenario
        The scenario whose blade-element plant is trimmed.

    Returns
    -------
    TrimResult
        As :func:`trim_of` without a starting trim.

    Raises
    ------
    rsra_sim.blade_element.params.TrimError
        The plant does not trim.
    """
    return trim_of(sc)
