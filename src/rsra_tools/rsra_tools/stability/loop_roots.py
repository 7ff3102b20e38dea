"""Discrete closed-loop roots of a scenario's controller on ANOTHER linear plant (pure numpy).

``rsra run`` checks the loop of the controller on the plant it was designed on. Experiment 3 of
docs/paper-reproduction.md asks a different question: the paper's gains (designed on the
paper's F, G) with and without rotor-state feedback, on the blade-element plant's own hover
linearisation. :func:`roots_on_plant` swaps the plant model of a scenario (the controller is
still designed from the scenario's ``model_file``) and returns the
:class:`rsra_tools.stability.closed_loop.ClosedLoop`.

``python -m rsra_tools.stability.loop_roots [--plant MODEL.yaml] [SCENARIO ...]`` prints the spectral
radius and the least-damped roots (s-plane, with their modal participation) of each.
"""
from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["roots_on_plant", "main"]


def roots_on_plant(scenario_name: str, plant_model_file: str | None = None):
    """Closed loop of a scenario's SAS + controller on another linear plant.

    Parameters
    ----------
    scenario_name : str
        Scenario name or path; its controller is designed from its own ``model_file``.
    plant_model_file : str, optional
        Model YAML of the linear plant flown (airloads off); default the scenario's own model.

    Returns
    -------
    ClosedLoop
        :func:`rsra_tools.stability.closed_loop.closed_loop` of the swapped scenario.

    Raises
    ------
    rsra_common.config.ConfigError
        A bad scenario (from loading it).
    NotModelled
        A part of the scenario the discrete model leaves out.
    """
    from rsra_common.model import load_model
    from rsra_tools.stability.closed_loop import closed_loop
    from rsra_tools.runs.scenario import load_scenario
    sc = load_scenario(scenario_name)
    st = dataclasses.replace(sc.simulator_settings, plant="linear")
    sc = dataclasses.replace(sc, simulator_settings=st)
    if plant_model_file:
        m, _ = load_model(plant_model_file)
        sc = dataclasses.replace(sc, model=m)
    return closed_loop(sc)


def _fmt(cl, n=6) -> str:
    s = cl.s_plane
    s = s[np.isfinite(s)]
    s = s[s.imag >= -1e-9]
    s = s[np.argsort(-s.real)][:n]
    return ", ".join(f"{z.real:+.3f}{z.imag:+.2f}j" for z in s)


def main(argv=None) -> int:
    """Command line: print the closed-loop roots of scenarios on linear plants (Markdown table).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``): scenario names, ``--plant MODEL.yaml``
        (repeatable).

    Returns
    -------
    int
        Exit status, 0.
    """
    import argparse
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.stability.loop_roots")
    ap.add_argument("scenarios", nargs="*", default=["hover_blade_element",
                                                     "hover_blade_element_filter_only"])
    ap.add_argument("--plant", action="append", default=None, metavar="MODEL.yaml",
                    help="linear plant model(s) (default: the paper's and the blade-element "
                         "hover linearisation)")
    a = ap.parse_args(argv)
    from rsra_common.paths import config_path
    plants = a.plant or [str(config_path("rsra_hover_model.yaml")),
                         str(config_path("blade_element_hover_linearised.yaml"))]
    print("| plant (linear) | scenario (controller) | spectral radius | stable | six rightmost "
          "roots s [1/s] (Im >= 0) |")
    print("|---|---|---|---|---|")
    for p in plants:
        for name in a.scenarios:
            cl = roots_on_plant(name, p)
            print(f"| {p.split('/')[-1]} | {name} ({cl.mode or 'SAS only'}) | "
                  f"{cl.spectral_radius:.5f} | {'yes' if cl.stable else 'NO'} | {_fmt(cl)} |")
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
