"""Issue 27 evidence for calibration (b)'s infeasibility: the nominal zeta of the paper's gains
with each fitted parameter at each bound (the others at the issue-19 plant clipped into the
bounds), then the most stabilising side of every parameter together, with every robust case.

    python docs/notes/fit_plant/explore_bounds.py OUT.json     (after source scripts/env.sh)
"""
import json, sys
from rsra_tools.studies import fit_plant as FP
from rsra_common.paths import config_path
b = FP.load_bounds(config_path("fit_plant_bounds.yaml"))
ev = FP.PlantEvaluator(b)
base = ev.base_values()
start = {p.name: min(p.upper, max(p.lower, base[p.name])) for p in b.parameters}
e0 = ev.evaluate(start)
z0 = e0.robust["nominal"][0]
print("start nominal", e0.robust["nominal"], flush=True)
best = dict(start); out = {}
for p in b.fitted:
    zs = {}
    for side, v in (("lower", p.lower), ("upper", p.upper)):
        try:
            e = ev.evaluate(dict(start, **{p.name: v}))
            zs[side] = e.robust["nominal"][0]
        except FP.FitError:
            zs[side] = float("nan")
    out[p.name] = zs
    good = max(zs, key=lambda k: zs[k] if zs[k] == zs[k] else -9)
    best[p.name] = p.lower if good == "lower" else p.upper
    print(p.name, zs, "->", good, flush=True)
e = ev.evaluate(best)
print("corner nominal", e.robust["nominal"], flush=True)
e = FP.full_robust(ev, e)
for k, v in e.robust.items(): print(" ", k, v, flush=True)
json.dump({"one_at_a_time": out, "corner": best, "corner_robust": {k: [v[0], v[1].real, v[1].imag] for k, v in e.robust.items()}}, open(sys.argv[1], "w"), indent=1)
