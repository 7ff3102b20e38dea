"""Issue 27 acceptance runs: a design at the nominal plant and at each one-at-a-time change of
the robust set (Omega +-2 %, lag damper +-20 %, weight +-5 %, hub +-0.5 ft), each
`rsra run --inproc` (truth-judged, the scenario's azimuth filters, the loop check on).

    python docs/notes/margins/acceptance_runs.py SCENARIO OUT_DIR [--allow-low-margin]

Each perturbed plant is a scenario file OUT_DIR/<case>.yaml: the base scenario with the
simulator overrides of `rsra_tools.stability.perturb.simulator_overrides` (the way
`rsra margins` perturbs the plant: `simulator.rotor.omega_scale`, and the changed
blade-element values under `simulator.blade_element.overrides`). Prints one Markdown row per
case (w_dot / p_dot / q_dot dB with the analysis's statistic, and the loop check's line).
"""
import json
import subprocess
import sys
from pathlib import Path

import yaml

from rsra_common.config import deep_merge, load_yaml
from rsra_tools.runs.scenario import load_scenario, scenario_path
from rsra_tools.stability.perturb import simulator_overrides

CASES = [("nominal", {}), ("Omega -2 %", {"omega": -2.0}), ("Omega +2 %", {"omega": 2.0}),
         ("lag damper -20 %", {"lag_damper": -20.0}), ("lag damper +20 %", {"lag_damper": 20.0}),
         ("weight -5 %", {"weight": -5.0}), ("weight +5 %", {"weight": 5.0}),
         ("hub -0.5 ft", {"hub_height": -0.5}), ("hub +0.5 ft", {"hub_height": 0.5})]


def _scenario_file(base: str, changes: dict, path: Path) -> Path:
    d = load_yaml(scenario_path(base))
    if changes:
        over = simulator_overrides(load_scenario(base), changes)
        d = deep_merge(d, {"simulator": over})
        d["description"] = f"{d.get('description', base)}; plant changed: {changes}"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


def _db(axis: dict) -> str:
    from rsra_tools.analysis.report import attenuation_text
    return attenuation_text(axis)


def main() -> int:
    base, out = sys.argv[1], Path(sys.argv[2])
    extra = [a for a in sys.argv[3:] if a.startswith("--")]
    out.mkdir(parents=True, exist_ok=True)
    print("| case | w_dot [dB] | p_dot [dB] | q_dot [dB] | loop check |")
    print("|---|---|---|---|---|")
    for label, changes in CASES:
        tag = label.replace(" ", "").replace("%", "pct").replace("+", "p").replace("-", "m")
        f = _scenario_file(base, changes, out / f"{tag}.yaml")
        cmd = ["rsra", "run", "--inproc", "--scenario", str(f), "--out", str(out / tag),
               "--json", *extra]
        p = subprocess.run(cmd, capture_output=True, text=True)
        note = ""
        if p.returncode == 2 and "--allow-low-margin" not in cmd:
            note = "refused: " + p.stderr.strip().splitlines()[-1][:220] + "; with --allow-low-margin: "
            p = subprocess.run(cmd + ["--allow-low-margin"], capture_output=True, text=True)
        loop = next((ln for ln in p.stderr.splitlines() if "least damp" in ln.lower()
                     or "loop" in ln.lower()), "")
        if p.returncode != 0:
            print(f"| {label} | exit {p.returncode} | | | {note}"
                  f"{p.stderr.strip().splitlines()[-1][:200]} |", flush=True)
            continue
        res = json.loads(p.stdout.strip().splitlines()[-1])
        ax = res["axes"]
        ring = res.get("off_harmonic_flagged") or []
        print(f"| {label} | {_db(ax['w_dot'])} | {_db(ax['p_dot'])} | {_db(ax['q_dot'])} | "
              f"{note}{loop.strip()[:200]}; off-harmonic flagged: {ring or 'none'} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
