"""The HIL robustness chart: truth attenuation against link latency, jitter and loss.

Reads the results table of ``rsra sweep docs/sweeps/link_robustness.yaml`` (one row per
case: ``link_latency_s``, ``link_jitter_s``, ``link_loss``, ``link_controller``, status and
the ``att_db.<axis>`` figures) and draws three panels, one line per controller variant:

- against latency (no jitter, no loss);
- against jitter at 1 ms latency (where jitter moves commands across a step boundary; with
  less than one period of delay in all, jitter costs nothing in this model);
- against loss (no latency, and at 4 ms).

The figure is the worst of the headline axes (w_dot, p_dot, q_dot) per case, each the
analysis' headline figure (the one-sided 95 % lower bound near the noise floor, else the
point estimate); a diverged or failed case is drawn at 0 dB with a cross. ``python -m rsra_tools.studies.link_chart
results.csv OUT_STEM`` writes ``OUT_STEM.png`` and ``OUT_STEM.md`` (the table behind it).
"""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

__all__ = ["load_rows", "headline", "write_chart", "breakpoints"]

HEADLINE = ("w_dot", "p_dot", "q_dot")
VARIANTS = ("fs_lqr", "fs_lqr_compensated", "hhc")
LABELS = {"fs_lqr": "FS-LQR (nominal loop delay)",
          "fs_lqr_compensated": "FS-LQR, loop_delay_steps + link delay", "hhc": "HHC"}


def _x(r, k) -> float:
    """A knob's value in a row (absent from the sweep: 0, the perfect link)."""
    return _f(r.get(k)) or 0.0


def _f(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def load_rows(path) -> list[dict]:
    """The rows of a sweep's results CSV, as strings.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    list of dict
        One ``{column: text}`` per case.

    Raises
    ------
    OSError
        The file cannot be read.
    """
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def axis_figure(row: dict, ax: str) -> float | None:
    """An axis' headline figure [dB]: the one-sided 95 % lower bound where the analysis
    gives one (``att_bound == lower_95``: the after level is near its noise floor), else
    the point estimate (as :func:`rsra_tools.studies.judge.attenuation_cell`)."""
    att, lo = _f(row.get(f"att_db.{ax}")), _f(row.get(f"att_ci95_lo_db.{ax}"))
    if row.get(f"att_bound.{ax}") == "lower_95" and lo is not None:
        if att is not None and lo > att:
            # a lower bound above its point estimate is not a bound (seen: 375 dB over
            # 56.6 dB, an after level under its noise); the level's 3-sigma floor instead
            return _f(row.get(f"floor_db.{ax}"))
        return lo
    return att


def headline(row: dict) -> float | None:
    """Worst headline-axis figure [dB] of a case (:func:`axis_figure`); 0 if it diverged or failed.

    Parameters
    ----------
    row : dict
        A results row (``status`` and the ``att_*`` columns).

    Returns
    -------
    float or None
        ``None`` when no headline axis has a figure.
    """
    if row.get("status", "ok") != "ok":
        return 0.0
    v = [x for x in (axis_figure(row, ax) for ax in HEADLINE) if x is not None]
    return min(v) if v else None


def _sel(rows, variant, **fixed):
    out = []
    for r in rows:
        if r.get("link_controller") != variant:
            continue
        if all(abs(_x(r, k) - v) < 1e-12 for k, v in fixed.items()):
            out.append(r)
    return out


def _series(rows, variant, x, **fixed):
    rs = sorted(_sel(rows, variant, **fixed), key=lambda r: _x(r, x))
    return ([_x(r, x) for r in rs], [headline(r) for r in rs],
            [r.get("status", "ok") != "ok" for r in rs])


def breakpoints(rows, threshold_db: float = 40.0) -> dict:
    """Per variant and knob (others zero): where the worst headline axis falls below threshold.

    Parameters
    ----------
    rows : list of dict
        Results rows.
    threshold_db : float
        The attenuation [dB] a case must keep.

    Returns
    -------
    dict
        Variant -> knob -> the smallest value below the threshold; ``None`` when it holds over
        the range, ``"n/a"`` when the knob is not in the sweep.
    """
    out: dict = {}
    for v in VARIANTS:
        out[v] = {}
        for x, fixed in (("link_latency_s", dict(link_jitter_s=0.0, link_loss=0.0)),
                         ("link_jitter_s", dict(link_latency_s=0.001, link_loss=0.0)),
                         ("link_loss", dict(link_latency_s=0.0, link_jitter_s=0.0))):
            xs, ys, _ = _series(rows, v, x, **fixed)
            if not xs:
                out[v][x] = "n/a"
                continue
            out[v][x] = next((a for a, b in zip(xs, ys) if b is not None and b < threshold_db),
                             None)
    return out


def write_chart(rows: list[dict], stem) -> dict[str, Path]:
    """Draw the three-panel chart and its table: ``STEM.png`` and ``STEM.md``.

    Parameters
    ----------
    rows : list of dict
        Results rows, each with a ``link_controller`` in ``VARIANTS``.
    stem : str or path-like
        Output path without suffix (parent directories made).

    Returns
    -------
    dict
        ``{"png": Path, "md": Path}``.

    Raises
    ------
    KeyError, ValueError
        A row without ``link_controller``, or with one not in ``VARIANTS``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    colours = dict(zip(VARIANTS, ("C0", "C1", "C2")))
    panels = (
        (axs[0], "link_latency_s", 1e3, "latency [ms] (no jitter, no loss)",
         [dict(link_jitter_s=0.0, link_loss=0.0)]),
        (axs[1], "link_jitter_s", 1e3, "jitter [ms] (latency 1 ms, no loss)",
         [dict(link_latency_s=0.001, link_loss=0.0)]),
        (axs[2], "link_loss", 100.0, "loss [%] (solid: no latency; dashed: 4 ms)",
         [dict(link_latency_s=0.0, link_jitter_s=0.0),
          dict(link_latency_s=0.004, link_jitter_s=0.0)]),
    )
    for ax, x, scale, label, fixeds in panels:
        for v in VARIANTS:
            for i, fixed in enumerate(fixeds):
                xs, ys, bad = _series(rows, v, x, **fixed)
                if not xs:
                    continue
                ax.plot([a * scale for a in xs], [b if b is not None else float("nan")
                                                  for b in ys],
                        "-o" if i == 0 else "--s", ms=4, color=colours[v],
                        label=LABELS[v] if i == 0 else None)
                ax.plot([a * scale for a, b in zip(xs, bad) if b], [0.0] * sum(bad), "kx")
        ax.axhline(40.0, color="0.5", lw=0.8, ls=":")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("truth attenuation, worst of w, p, q [dB]\n(95 % lower bound near the floor)")
    axs[0].legend(fontsize=7, loc="lower left")
    fig.suptitle("HIL link robustness (in process, lockstep; x = diverged)", fontsize=10)
    fig.tight_layout()
    png = stem.with_suffix(".png")
    fig.savefig(png, dpi=110)
    plt.close(fig)
    md = stem.with_suffix(".md")
    lines = ["| controller | latency [ms] | jitter [ms] | loss [%] | status | "
             "w_dot | p_dot | q_dot [dB] |", "|---|---|---|---|---|---|---|---|"]
    key = (lambda r: (VARIANTS.index(r["link_controller"]), _x(r, "link_latency_s"),
                      _x(r, "link_jitter_s"), _x(r, "link_loss")))
    for r in sorted(rows, key=key):
        att = " | ".join("–" if axis_figure(r, a) is None else
                         ("≥ " if r.get(f"att_bound.{a}") == "lower_95"
                          and (axis_figure(r, a) or 0.0) > 0.0 else "")
                         + f"{axis_figure(r, a):.1f}" for a in HEADLINE)
        lines.append(f"| {r['link_controller']} | {1e3 * _x(r, 'link_latency_s'):g} | "
                     f"{1e3 * _x(r, 'link_jitter_s'):g} | {100 * _x(r, 'link_loss'):g} | "
                     f"{r.get('status', 'ok')} | {att} |")
    md.write_text("\n".join(lines) + "\n")
    return {"png": png, "md": md}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m rsra_tools.studies.link_chart results.csv OUT_STEM",
              file=sys.stderr)
        return 2
    rows = load_rows(argv[0])
    paths = write_chart(rows, argv[1])
    for v, b in breakpoints(rows).items():
        print(v, {k: ("holds" if x is None else x if isinstance(x, str)
                      else f"< 40 dB from {x:g}") for k, x in b.items()})
    print(f"chart: {paths['png']}  table: {paths['md']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
