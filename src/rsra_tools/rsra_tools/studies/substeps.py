"""How many RK4 sub-steps the blade-element plant needs: its figures against a reference count.

For each sub-step count, against the reference count (default 8) and against 32:

* the 5/rev transfer matrix of the simulated plant (:func:`.nrev_response.nrev_response`:
  SAS on, vibration source off; w_dot, q_dot, p_dot and beta_0, beta_1c, beta_1s per B1s,
  theta_C, A1s): the largest amplitude difference [%] and phase difference [deg];
* the main job's figures on the blade-element plant (``hover_blade_element`` in process,
  judged on the truth channel): the 5/rev level before and after switch-on and its phase,
  per axis w_dot, p_dot, q_dot, and the attenuation;
* the step cost: derivative calls per step (4 per sub-step and one at the step end).

The trim does not depend on the count (it marches the periodic orbit at 256 RK4 steps per
revolution, :mod:`rsra_sim.blade_element.trim`), so it is computed once and shared.

    python -m rsra_tools.studies.substeps [--counts 1 2 4 8 16 32] [--reference 8]
"""
from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["transfer_trim", "transfer_at", "main_job_figures", "compare", "main"]

AXES = ("w_dot", "p_dot", "q_dot")


def _overrides(substeps: int) -> dict:
    return {"integration": {"substeps": int(substeps)}}


def transfer_trim():
    """The trim the transfer runs start from (vibration source off; any sub-step count)."""
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from rsra_sim.blade_element.params import load_blade_element_params
    from rsra_sim.blade_element.trim import trim
    from .nrev_response import blade_settings
    model, _ = load_model(config_path("rsra_hover_model.yaml"))
    params = load_blade_element_params(
        None, overrides=blade_settings().blade_element_overrides, model_omega=model.omega)
    return trim(params, params.trim_speed_kt)


def transfer_at(substeps: int, trim_result=None, duration_s: float = 1.5) -> np.ndarray:
    """(6, 3) complex 5/rev transfer of the blade-element plant at ``substeps`` [unit per rad].

    Parameters
    ----------
    substeps : int
        RK4 sub-steps per step of the plant.
    trim_result : TrimResult, optional
        The trim every input's plant starts on (:func:`transfer_trim`); default each plant
        trims itself.
    duration_s : float
        Run length per input [s]; the fit starts after 0.5 s.

    Returns
    -------
    ndarray, shape (6, 3), complex
        As :func:`.nrev_response.nrev_response` (outputs by ``OUTPUTS``, inputs by
        ``INPUTS``).
    """
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from .nrev_response import blade_settings, nrev_response
    model, _ = load_model(config_path("rsra_hover_model.yaml"))
    settings = blade_settings(_overrides(substeps))
    factory = None
    if trim_result is not None:
        from rsra_sim.blade_element.params import load_blade_element_params
        from rsra_sim.blade_element.plant import BladeElementPlant
        params = load_blade_element_params(
            None, overrides=settings.blade_element_overrides, model_omega=model.omega)

        def factory():
            return BladeElementPlant(params, model, dt=1.0 / settings.step_rate_hz,
                                     trim_result=trim_result)
    return nrev_response(model, settings, duration_s=duration_s, plant_factory=factory)


def main_job_figures(substeps: int, scenario: str = "hover_blade_element") -> dict:
    """The main job's figures of ``scenario`` run in process at ``substeps``, judged on the truth.

    Parameters
    ----------
    substeps : int
        RK4 sub-steps per step of the plant.
    scenario : str
        Scenario name (a blade-element plant).

    Returns
    -------
    dict
        Per axis (w_dot, p_dot, q_dot): ``n_rev_before``, ``n_rev_after`` [unit],
        ``phase_before_deg``, ``phase_after_deg`` [deg], ``attenuation_db`` [dB].

    Raises
    ------
    rsra_common.config.ConfigError
        A bad scenario.
    """
    from rsra_tools.analysis import analyze
    from rsra_tools.bag.memory import run_data
    from rsra_tools.runs.inproc import run_inproc
    from rsra_tools.runs.scenario import load_scenario
    sc = load_scenario(scenario)
    over = dict(sc.simulator_settings.blade_element_overrides or {})
    over.update(_overrides(substeps))
    st = dataclasses.replace(sc.simulator_settings, blade_element_overrides=over)
    r = run_inproc(dataclasses.replace(sc, simulator_settings=st))
    a = analyze(run_data(r))
    keys = ("n_rev_before", "n_rev_after", "phase_before_deg", "phase_after_deg",
            "attenuation_db")
    return {ax: {k: a["axes"][ax][k] for k in keys} for ax in AXES}


def compare(H: np.ndarray, H_ref: np.ndarray) -> tuple[float, float]:
    """Largest amplitude difference [%] and phase difference [deg] of H against H_ref.

    Parameters
    ----------
    H, H_ref : ndarray, complex, same shape
        Transfer matrices (``H_ref`` without zero entries).

    Returns
    -------
    amp_pct : float
        ``max |(|H| / |H_ref|) - 1|`` [%].
    phase_deg : float
        ``max |angle(H / H_ref)|`` [deg].
    """
    amp = np.max(np.abs(np.abs(H) / np.abs(H_ref) - 1.0)) * 100.0
    ph = np.max(np.abs(np.degrees(np.angle(H / H_ref))))
    return float(amp), float(ph)


def _figures_diff(f: dict, ref: dict) -> tuple[float, float, float]:
    """Largest level difference [%], phase difference [deg], attenuation difference [dB]
    (figures a run does not have, e.g. the after window of an open-loop run, left out)."""
    def pairs(keys):
        return [(f[a][k], ref[a][k]) for a in AXES for k in keys
                if f[a][k] is not None and ref[a][k] is not None]
    lv = [abs(x / y - 1.0) * 100.0 for x, y in pairs(("n_rev_before", "n_rev_after"))]
    ph = [abs((x - y + 180.0) % 360.0 - 180.0)
          for x, y in pairs(("phase_before_deg", "phase_after_deg"))]
    at = [abs(x - y) for x, y in pairs(("attenuation_db",))]
    return max(lv, default=0.0), max(ph, default=0.0), max(at, default=0.0)


def main(argv=None) -> int:
    """Command line: each sub-step count's transfer and main-job figures against the reference.

    Parameters
    ----------
    argv : list of str, optional
        ``--counts N ...``, ``--reference N``, ``--scenarios NAME ...`` (default
        ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status, 0.
    """
    import argparse
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.studies.substeps")
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 2, 4, 8, 16, 32])
    ap.add_argument("--reference", type=int, default=8)
    ap.add_argument("--scenarios", nargs="+", default=["hover_blade_element"],
                    help="main-job scenarios (the first is in the transfer table)")
    a = ap.parse_args(argv)
    tr = transfer_trim()
    counts = sorted(set(a.counts) | {a.reference, 32})
    H = {n: transfer_at(n, tr) for n in counts}
    F = {n: main_job_figures(n, a.scenarios[0]) for n in counts}
    print(f"Blade-element plant: each sub-step count against {a.reference} and 32 "
          "(python -m rsra_tools.studies.substeps)\n")
    print(f"| sub-steps | derivative calls / step | 5/rev transfer vs {a.reference}: amp % / "
          f"phase ° | vs 32 | main job vs {a.reference}: level % / phase ° / attenuation dB |")
    print("|---|---|---|---|---|")
    for n in counts:
        va, vp = compare(H[n], H[a.reference])
        wa, wp = compare(H[n], H[32])
        lv, ph, at = _figures_diff(F[n], F[a.reference])
        print(f"| {n} | {4 * n + 1} | {va:.4f} / {vp:.4f} | {wa:.4f} / {wp:.4f} | "
              f"{lv:.4f} / {ph:.4f} / {at:.4f} |")
    for sc in a.scenarios[1:]:
        G = {n: main_job_figures(n, sc) for n in counts}
        print(f"\n{sc}: main job vs {a.reference}: level % / phase ° / attenuation dB: " +
              "; ".join(f"{n}: " + " / ".join(f"{x:.4f}" for x in _figures_diff(G[n], G[a.reference]))
                        for n in counts))
    print(f"\nMain job figures ({a.scenarios[0]}, truth, 5/rev):")
    for n in counts:
        print(f"  {n:2d} sub-steps: " + "; ".join(
            f"{ax} {F[n][ax]['n_rev_before']:.4g} -> {F[n][ax]['n_rev_after']:.4g} "
            f"({F[n][ax]['attenuation_db']:.2f} dB, {F[n][ax]['phase_before_deg']:.1f}°)"
            for ax in AXES))
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
