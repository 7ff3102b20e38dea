"""``rsra sweep SPEC.yaml``: run a grid / Monte Carlo sweep of in-process cases.

    rsra sweep SPEC.yaml [--out DIR] [--workers N] [--scheduler tcp://HOST:PORT]
                         [--dry-run] [--write-bags] [--no-plots] [--json]

Every case is validated before any runs (see :mod:`rsra_tools.studies.sweep` for the spec). The
cases run on a local process pool sized to the cores (``--workers``), or on a Dask
distributed cluster (``--scheduler``); results stream back as they finish, one progress
line each, and are stored as ``DIR/cases/<hash>.json`` so a rerun of the same spec and
``--out`` resumes (finished cases are not rerun). At the end ``DIR/results.csv`` (and
``results.parquet`` when pyarrow is installed) holds one row per case and ``DIR/plots/``
the attenuation against each parameter and the worst case per controller. An HHC case
flies the T identified once on the base scenario's nominal plant.

A case whose loop is damped below ``loop_check.min_damping`` is a row with status
``refused`` (``--allow-low-margin`` runs it, the row says ``low_margin``).

Exit codes: 0 all cases ran (diverged, refused or failed cases are rows, not errors), 2 bad spec
or unreachable scheduler, 130 interrupted (finished cases are kept).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rsra_common.config import ConfigError

from rsra_tools.console import say

if TYPE_CHECKING:
    from rsra_tools.studies.sweep import SweepSpec

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra sweep`` arguments to ``parser``.

    Arguments: ``spec`` (sweep spec YAML), ``--out DIR`` (default ``runs/sweeps/<spec>``),
    ``--workers N`` (local pool size; default the cores), ``--scheduler tcp://HOST:PORT`` (a
    Dask distributed scheduler), ``--connect-timeout S`` (default 5), ``--dry-run`` (validate
    and list the cases), ``--write-bags`` (analyse each case through a written bag),
    ``--no-plots``, ``--json`` (a JSON summary), ``--allow-low-margin`` (run cases damped below
    ``loop_check.min_damping``; else rows with status ``refused``).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("spec", help="sweep spec (YAML)")
    parser.add_argument("--out", metavar="DIR",
                        help="sweep directory (default runs/sweeps/<spec>)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="local process pool size (default: the cores)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="run the cases on this Dask distributed scheduler")
    parser.add_argument("--connect-timeout", type=float, default=5.0, metavar="S",
                        help="bound on reaching the scheduler [s] (default 5)")
    parser.add_argument("--dry-run", action="store_true", help="validate and list the cases")
    parser.add_argument("--write-bags", action="store_true",
                        help="analyse each case through a written/read bag (slower)")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--json", action="store_true", help="print a JSON summary")
    parser.add_argument("--allow-low-margin", action="store_true",
                        help="run cases whose loop is damped below loop_check.min_damping "
                             "(else they are rows with status refused)")


def _short(row: dict) -> str:
    from rsra_tools.studies.judge import attenuation_cell
    figs = " ".join(f"{ax} {attenuation_cell(row, ax)}" for ax in ("w_dot", "p_dot", "q_dot"))
    st = row.get("status")
    return f"{st}: {figs} dB" if st == "ok" else f"{st}: {row.get('reason', '')[:100]}"


class LocalExecutor:
    """``concurrent.futures`` process pool (spawned workers: no forked ROS/BLAS state)."""

    name = "local"

    def __init__(self, workers: int):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor
        self.workers = workers
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))

    def run(self, fn, items, **kw):
        """Submit ``fn(item, **kw)`` for every item; yield the results as they finish.

        Parameters
        ----------
        fn : callable
            Picklable (the workers are spawned processes).
        items : iterable
        **kw
            Keyword arguments for every call.

        Yields
        ------
        object
            Each call's result, in completion order; a call's exception is raised here. On exit
            (including an exception or a closed generator) the unfinished calls are cancelled.
        """
        from concurrent.futures import as_completed
        futs = [self.pool.submit(fn, it, **kw) for it in items]
        try:
            for f in as_completed(futs):
                yield f.result()
        finally:
            for f in futs:
                f.cancel()

    def close(self):
        """Shut the pool down, cancelling the queued calls and waiting for the running ones."""
        self.pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor:
    """A Dask distributed client; unreachable scheduler -> ConfigError naming the address."""

    name = "dask"

    def __init__(self, address: str, timeout_s: float):
        try:
            from distributed import Client
        except ImportError as exc:
            raise ConfigError("--scheduler", f"the distributed package is not installed "
                                             f"({exc})") from None
        if not address.startswith(("tcp://", "tls://", "inproc://", "ucx://", "ws://")):
            raise ConfigError("--scheduler", f"expected tcp://HOST:PORT, got {address!r}")
        try:
            self.client = Client(address, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError("--scheduler", f"cannot reach the Dask scheduler at {address} "
                                             f"within {timeout_s:g} s ({type(exc).__name__}: "
                                             f"{exc})") from None
        info = self.client.scheduler_info()
        self.workers = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
        self.address = address

    def run(self, fn, items, **kw):
        """Submit ``fn(item, **kw)`` to the cluster for every item; yield the results as they finish.

        Parameters
        ----------
        fn : callable
        items : iterable of dict
            Each with a ``hash`` (the task key is ``rsra-case-<hash>``).
        **kw
            Keyword arguments for every call.

        Yields
        ------
        object
            Each call's result, in completion order; a call's exception is raised here. On exit
            the remaining futures are cancelled.
        """
        from distributed import as_completed
        futs = [self.client.submit(fn, it, pure=False, key=f"rsra-case-{it['hash']}", **kw)
                for it in items]
        try:
            for f in as_completed(futs):
                yield f.result()
        finally:
            self.client.cancel(futs)

    def close(self):
        """Close the Dask client."""
        self.client.close()


def write_table(rows: list[dict], out: Path) -> dict[str, Path]:
    """Write the sweep's table: ``results.csv`` always, ``results.parquet`` if pyarrow imports.

    Parameters
    ----------
    rows : list of dict
        One per case; the columns are every key, in first-seen order (None written as empty).
    out : pathlib.Path
        Existing sweep directory.

    Returns
    -------
    dict of str to pathlib.Path
        ``csv`` and, with pyarrow, ``parquet``.
    """
    import csv
    cols = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    paths = {}
    p = out / "results.csv"
    with open(p, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    paths["csv"] = p
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    table = pa.Table.from_pylist([{k: r.get(k) for k in cols} for r in rows])
    pq.write_table(table, out / "results.parquet")
    paths["parquet"] = out / "results.parquet"
    return paths


def run(args: argparse.Namespace) -> int:
    """``rsra sweep``: validate every case, run those not finished yet, write the table.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when every case ran (diverged, refused or failed cases are rows),
        :data:`EXIT_BAD_INPUT` for a bad spec or an unreachable scheduler, 130 when
        interrupted (the finished cases are kept).
    """
    from rsra_tools.studies.sweep import expand_cases, load_spec, validate_cases
    t_start = time.monotonic()
    try:
        spec = load_spec(args.spec)
        cases = validate_cases(spec, expand_cases(spec))
        if args.workers is not None and args.workers < 1:
            raise ConfigError("--workers", f"must be >= 1, got {args.workers}")
    except ConfigError as exc:
        print(f"rsra sweep: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out or os.path.join("runs", "sweeps", Path(args.spec).stem))
    say(True, f"sweep {args.spec}: {len(cases)} cases on base {spec.base} -> {out}")
    if args.dry_run:
        for c in cases:
            print(c["hash"], json.dumps(c["params"], sort_keys=True))
        return 0
    cdir = out / "cases"
    cdir.mkdir(parents=True, exist_ok=True)
    done = _finished_cases(cases, cdir)
    todo = [c for c in cases if c["hash"] not in done]
    if done:
        say(True, f"resuming: {len(done)} cases already finished, {len(todo)} to run")
    try:
        t_text = _hhc_t_text(spec, todo)
        ex = DaskExecutor(args.scheduler, args.connect_timeout) if args.scheduler else \
            LocalExecutor(args.workers or os.cpu_count() or 1)
    except ConfigError as exc:
        print(f"rsra sweep: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    say(True, f"executor: {ex.name} ({ex.workers} workers)")
    t_run = time.monotonic()
    code, n_new = _run_cases(args, ex, cases, todo, done, cdir, t_text)
    wall = time.monotonic() - t_run
    rows = [done[c["hash"]] for c in cases if c["hash"] in done]
    paths = write_table(rows, out)
    plots = {}
    if not args.no_plots and rows:
        from rsra_tools.studies.sweep_plots import write_sweep_plots
        plots = write_sweep_plots(rows, list(cases[0]["params"]), out / "plots")
    status = {s: sum(1 for r in rows if r.get("status") == s)
              for s in ("ok", "diverged", "refused", "failed")}
    rate = 60 * n_new / wall if n_new and wall > 0 else None
    summary = {"spec": str(args.spec), "out": str(out), "cases": len(cases), "ran": n_new,
               "resumed": len(cases) - len(todo), "status": status, "executor": ex.name,
               "workers": ex.workers, "wall_s": wall, "cases_per_min": rate,
               "total_s": time.monotonic() - t_start,
               "table": {k: str(v) for k, v in paths.items()},
               "plots": {k: str(v) for k, v in plots.items()}}
    (out / "sweep.json").write_text(json.dumps(summary, indent=1) + "\n")
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{len(rows)}/{len(cases)} cases ({status['ok']} ok, {status['diverged']} diverged, "
              f"{status['refused']} refused (loop_check), {status['failed']} failed); ran {n_new} in {wall:.1f} s on {ex.name} "
              f"({ex.workers} workers)" + (f": {rate:.1f} cases/min" if rate else ""))
        print(f"table: {paths['csv']}" + (f"  plots: {out / 'plots'}" if plots else ""))
    return code


def _finished_cases(cases: list[dict[str, Any]], cdir: Path) -> dict[str, dict[str, Any]]:
    """The rows of the cases a previous run of this spec already finished, by case hash."""
    done = {}
    for c in cases:
        f = cdir / f"{c['hash']}.json"
        if f.exists():
            try:
                done[c["hash"]] = json.loads(f.read_text())
            except ValueError:
                pass  # a torn file from an interrupted write: run it again
    return done


def _hhc_t_text(spec: SweepSpec, todo: list[dict[str, Any]]) -> str | None:
    """The T file's text every HHC case flies (identified once on the base scenario's
    nominal plant, or its own ``hhc.t_file``); None when no case to run is an HHC one."""
    from rsra_tools.studies.sweep import base_scenario
    if not any(c["params"].get("controller", c["scenario"].get("controller_type")) == "hhc"
               for c in todo):
        return None
    from rsra_tools.studies.t_matrix import nominal_t_file
    sc = base_scenario(spec)
    tf = sc.hhc_settings.t_file or nominal_t_file(sc)
    t_text = Path(tf).read_text()
    say(True, f"hhc cases fly the T identified on the base's nominal plant: {tf}")
    return t_text


def _run_cases(args: argparse.Namespace, ex: LocalExecutor | DaskExecutor,
               cases: list[dict[str, Any]], todo: list[dict[str, Any]],
               done: dict[str, dict[str, Any]], cdir: Path, t_text: str | None
               ) -> tuple[int, int]:
    """Run ``todo`` on ``ex``, each row stored (atomically) as it comes and added to
    ``done``, one progress line each; ``(exit code, cases run)`` (130: interrupted)."""
    from rsra_tools.studies.sweep import run_case
    code = 0
    t_run = time.monotonic()
    n_new = 0
    try:
        for row in ex.run(run_case, todo, t_text=t_text, write_bag=args.write_bags,
                          allow_low_margin=args.allow_low_margin):
            tmp = cdir / f".{row['case']}.json.tmp"
            tmp.write_text(json.dumps(row, allow_nan=False, default=str) + "\n")
            os.replace(tmp, cdir / f"{row['case']}.json")
            done[row["case"]] = row
            n_new += 1
            el = time.monotonic() - t_run
            desc = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                             for k, v in sorted(row.items()) if k in cases[row["index"]]["params"])
            say(True, f"[{len(done):>{len(str(len(cases)))}}/{len(cases)}] {row['case'][:8]} "
                       f"{desc}: {_short(row)} ({60 * n_new / max(el, 1e-9):.1f} cases/min)")
    except KeyboardInterrupt:
        print(f"rsra sweep: interrupted; {len(done)} of {len(cases)} cases kept in {cdir} "
              "(rerun to resume)", file=sys.stderr)
        code = 130
    finally:
        ex.close()
    return code, n_new
