"""The HHC's preparation for ``rsra run``: its T file checked and copied, and which T each
of its convergence checks uses (run.json ``hhc.references``)."""
from __future__ import annotations

from pathlib import Path

from rsra_common.config import ConfigError

from rsra_tools.console import say

__all__ = ["prepare_hhc", "hhc_references"]


def prepare_hhc(to_stderr: bool, sc, out: Path):
    """The scenario with a checked T file copied into the run directory (``tmatrix.yaml``).

    Without ``hhc.t_file`` the T is identified on the nominal plant (cached); with
    ``check_reference: model`` on another plant, the T identified on the run's own is the
    design-time check reference. Building the HHC refuses a mismatched or non-convergent T
    before any process starts.

    Parameters
    ----------
    to_stderr : bool
        Progress to stderr (``--json``) instead of stdout.
    sc : Scenario
        With ``hhc_settings``.
    out : Path
        The run directory.

    Returns
    -------
    Scenario
        ``sc`` with ``hhc.t_file`` the copy (and the check reference, if made).

    Raises
    ------
    ConfigError
        ``hhc.t_file``: unreadable, mismatched, or without a convergent update.
    """
    import shutil
    from rsra_tools.studies.t_matrix import (nominal_t_file, run_t_file, with_check_reference,
                                             with_t_file)
    from vibration_controller.hhc import TMatrixError, build_hhc_controller
    from rsra_common.interfaces import period_ns
    src = sc.hhc_settings.t_file
    if not src:
        say(to_stderr, "hhc: identifying T on the nominal plant (cached) ...")
        src = nominal_t_file(sc)
    dst = out / "tmatrix.yaml"
    try:
        shutil.copyfile(src, dst)
    except OSError as exc:
        raise ConfigError("hhc.t_file", f"cannot read {src}: {exc.strerror or exc}") from None
    sc = with_t_file(sc, str(dst))
    if sc.hhc_settings.check_reference == "model":
        ref = run_t_file(sc)   # a plant other than the nominal: its own T is the reference
        if ref is not None:
            sc = with_check_reference(sc, ref)
    try:  # refuse a mismatched or non-convergent T before any process starts
        build_hhc_controller(sc.model_file, sc.hhc_settings, period_ns(sc.step_rate_hz) * 1e-9)
    except TMatrixError as exc:
        raise ConfigError("hhc.t_file", str(exc)) from None
    return sc


def hhc_references(s) -> dict:
    """Which T each check of the HHC uses (run.json ``hhc.references``).

    The plant-derived reference is used only before the run, unless ``check.online:
    oracle`` (a study, named so).

    Parameters
    ----------
    s : HhcSettings
        ``identification``, ``check_online``, ``check_reference``.

    Returns
    -------
    dict
        ``design_time_check``, ``online_recheck`` (None without online identification),
        ``plant_reference_online`` (bool) and a ``note``.
    """
    online = s.identification == "online"
    oracle = online and s.check_online == "oracle" and s.check_reference != "none"
    return {"design_time_check": s.check_reference,
            "online_recheck": (None if not online else
                               f"oracle: {s.check_reference}" if oracle else "last accepted T"),
            "plant_reference_online": oracle,
            "note": ("ORACLE: online estimates re-checked on the plant-derived reference "
                     f"{s.check_reference} (a study; not a flight computer)" if oracle else
                     f"convergence checked before the run against {s.check_reference}; "
                     + ("online estimates re-checked on the last accepted T only"
                        if online else "fixed T, no online re-check"))}
