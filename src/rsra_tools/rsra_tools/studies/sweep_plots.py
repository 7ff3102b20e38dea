"""Figures of a sweep table: attenuation against each parameter, worst case per controller."""
from __future__ import annotations

import math
from typing import Any
from pathlib import Path

from rsra_tools.studies.judge import AXES

__all__ = ["write_sweep_plots", "worst_case", "group_key"]


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _num(v):
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) \
        else None


def group_key(row: dict) -> str:
    """The group of a sweep row: its controller, link controller or label (else ``"run"``).

    Parameters
    ----------
    row : dict
        A results row.

    Returns
    -------
    str
    """
    return str(row.get("controller") or row.get("link_controller") or row.get("label") or "run")


def worst_case(rows: list[dict]) -> dict:
    """Per group: cases, ok, worst (lowest) attenuation per axis [dB] and the case holding it.

    A diverged or failed case is the worst possible outcome of its group: it is counted in
    ``not_ok`` and gives no attenuation (reported as "diverged/failed" by the caller). A case
    judged one-sided counts with its 95 % lower bound.

    Parameters
    ----------
    rows : list of dict
        Results rows (``status``, ``att_db.<axis>``, ``att_bound.<axis>``,
        ``att_ci95_lo_db.<axis>``, ``case`` or ``label``).

    Returns
    -------
    dict
        Group -> ``{"cases", "ok", "not_ok", "worst": {axis: dB or None}, "worst_case":
        {axis: case}, "worst_is_bound": {axis: bool}}`` (the last only once an axis has a
        figure).
    """
    out: dict[str, dict[str, Any]] = {}
    for r in rows:
        g = out.setdefault(group_key(r), {"cases": 0, "ok": 0, "not_ok": 0,
                                          "worst": {ax: None for ax in AXES},
                                          "worst_case": {ax: None for ax in AXES}})
        g["cases"] += 1
        if r.get("status", "ok") != "ok":
            g["not_ok"] += 1
            continue
        g["ok"] += 1
        for ax in AXES:
            # the figure the case can claim: its 95 % lower bound where it is only bounded
            one_sided = r.get(f"att_bound.{ax}") == "lower_95"
            v = _num(r.get(f"att_ci95_lo_db.{ax}" if one_sided else f"att_db.{ax}"))
            if v is not None and (g["worst"][ax] is None or v < g["worst"][ax]):
                g["worst"][ax] = v
                g["worst_case"][ax] = r.get("case") or r.get("label")
                g.setdefault("worst_is_bound", {})[ax] = one_sided
    return out


def write_sweep_plots(rows: list[dict], params: list[str], plot_dir) -> dict[str, Path]:
    """Write attenuation against each swept parameter, and the worst case per group, as PNGs.

    Parameters
    ----------
    rows : list of dict
        Results rows.
    params : list of str
        The swept parameters (column names); controller columns are skipped.
    plot_dir : str or path-like
        Directory (made if missing).

    Returns
    -------
    dict
        Parameter -> PNG path, and ``"worst_case"`` -> its PNG path.

    Raises
    ------
    KeyError
        A row without one of ``params``.
    """
    plt = _plt()
    d = Path(plot_dir)
    d.mkdir(parents=True, exist_ok=True)
    paths = {}
    groups = sorted({group_key(r) for r in rows})
    ok = [r for r in rows if r.get("status", "ok") == "ok"]
    for p in params:
        if p in ("controller", "link_controller"):
            continue
        numeric = all(_num(r.get(p)) is not None for r in rows)
        fig, axs = plt.subplots(1, len(AXES), figsize=(4 * len(AXES), 3.4), sharey=True)
        cats = sorted({str(r.get(p)) for r in rows})
        for ax_i, ax in enumerate(AXES):
            a = axs[ax_i]
            for g in groups:
                rs = [r for r in ok if group_key(r) == g and _num(r.get(f"att_db.{ax}"))]
                xs = [r[p] if numeric else cats.index(str(r[p])) for r in rs]
                a.plot(xs, [r[f"att_db.{ax}"] for r in rs], "o", ms=3, alpha=0.7, label=g)
            bad = [r for r in rows if r.get("status", "ok") != "ok"]
            if bad:
                a.plot([r[p] if numeric else cats.index(str(r[p])) for r in bad], [0] * len(bad),
                       "kx", label="diverged/failed")
            if not numeric:
                a.set_xticks(range(len(cats)), cats)
            a.set_title(f"N/rev {ax}")
            a.set_xlabel(p)
            a.grid(alpha=0.3)
        axs[0].set_ylabel("attenuation [dB]")
        axs[0].legend(fontsize=7)
        fig.tight_layout()
        paths[p] = d / f"attenuation_vs_{p.replace('.', '_')}.png"
        fig.savefig(paths[p], dpi=110)
        plt.close(fig)
    wc = worst_case(rows)
    fig, a = plt.subplots(figsize=(6, 3.4))
    width = 0.8 / max(len(groups), 1)
    for i, g in enumerate(groups):
        vals = [wc[g]["worst"][ax] or 0.0 for ax in AXES]
        a.bar([j + i * width for j in range(len(AXES))], vals, width,
              label=f"{g} ({wc[g]['not_ok']} of {wc[g]['cases']} diverged/failed)")
    a.set_xticks([j + 0.4 - width / 2 for j in range(len(AXES))], list(AXES))
    a.set_ylabel("worst-case attenuation [dB]")
    a.set_title(f"worst case over {len(rows)} cases")
    a.grid(alpha=0.3, axis="y")
    a.legend(fontsize=7)
    fig.tight_layout()
    paths["worst_case"] = d / "worst_case.png"
    fig.savefig(paths["worst_case"], dpi=110)
    plt.close(fig)
    return paths
