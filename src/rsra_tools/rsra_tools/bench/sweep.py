"""``rsra sweep`` cases per minute on the local process pool and on a Dask LocalCluster."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any


def bench_sweep(workdir: Path, samples: int = 4, duration_s: float = 4.0) -> dict:
    """Cases per minute of ``rsra sweep`` (linear plant) on the local pool and on a Dask cluster.

    The sweep crosses fs_lqr and hhc with ``samples`` uniform rotor-speed scales; the HHC's T is
    identified (and cached under ``workdir/cache``) before the timed sweeps, so both executors
    time the cases only. The Dask half runs on a two-worker ``distributed.LocalCluster``.

    Parameters
    ----------
    workdir : pathlib.Path
        Existing directory for the spec, the cache and both sweeps' outputs.
    samples : int
        Samples per controller (``2 * samples`` cases).
    duration_s : float
        Simulated duration of each case [s].

    Returns
    -------
    dict
        ``cases``, ``duration_s``, and per executor (``local``, ``dask``) its ``workers``,
        ``wall_s`` and ``cases_per_min``.

    Raises
    ------
    RuntimeError
        If a sweep exits non-zero (the end of its stderr in the message).
    subprocess.TimeoutExpired
        If a sweep takes over 30 min.
    """
    import yaml
    spec = {"base": "hover", "duration_s": duration_s, "seed": 1, "samples": samples,
            "parameters": {"controller": {"grid": ["fs_lqr", "hhc"]},
                           "omega_scale": {"uniform": [0.97, 1.03]}}}
    path = workdir / "bench-sweep.yaml"
    path.write_text(yaml.safe_dump(spec))
    env = dict(os.environ, RSRA_CACHE_DIR=str(workdir / "cache"))
    cmd = [sys.executable, "-m", "rsra_tools.cli", "sweep", str(path), "--no-plots", "--json"]

    def sweep(out, *extra):
        p = subprocess.run(cmd + ["--out", str(workdir / out), *extra], capture_output=True,
                           text=True, env=env, timeout=1800)
        if p.returncode != 0:
            raise RuntimeError(f"sweep failed: {p.stderr[-800:]}")
        return json.loads(p.stdout.strip().splitlines()[-1])
    from rsra_tools.studies.t_matrix import nominal_t_file
    from rsra_tools.runs.scenario import load_scenario
    old = os.environ.get("RSRA_CACHE_DIR")
    os.environ["RSRA_CACHE_DIR"] = env["RSRA_CACHE_DIR"]
    try:
        nominal_t_file(load_scenario("hover", duration_s=duration_s, controller_type="hhc"))
    finally:
        if old is None:
            os.environ.pop("RSRA_CACHE_DIR")
        else:
            os.environ["RSRA_CACHE_DIR"] = old
    out: dict[str, Any] = {"cases": 2 * samples, "duration_s": duration_s}
    loc = sweep("sweep-local")
    out["local"] = {"workers": loc["workers"], "wall_s": loc["wall_s"],
                    "cases_per_min": loc["cases_per_min"]}
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        dk = sweep("sweep-dask", "--scheduler", cluster.scheduler_address)
    out["dask"] = {"workers": dk["workers"], "wall_s": dk["wall_s"],
                   "cases_per_min": dk["cases_per_min"]}
    return out
