"""The Foxglove layouts shipped in ``docs/foxglove/`` (built with foxglove-sdk's layout API).

``python -m rsra_tools.live.layouts docs/foxglove`` rewrites them; a test checks the
committed files equal what this module builds.

* ``rsra_live.json``: a live run (``rsra run --live``) or a bag (with its ``foxglove.mcap``
  from ``rsra analyze --foxglove`` for the envelope panels): accelerations p_dot, q_dot,
  w_dot sensed and truth (the truth mean over each step) through the switch-on, the
  swashplate commands, the N/rev envelopes per revolution with the level at switch-on, the
  controller's N/rev command amplitude, the controller flags, the live/simulator status;
  a "stations" tab with the elastic fuselage's station accelerometers.
* ``rsra_compare.json``: two runs side by side, each written by
  ``rsra analyze BAG --foxglove --foxglove-prefix /a`` (and ``/b``): their N/rev envelopes,
  accelerations and commands on shared axes.
"""
from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["live_layout", "compare_layout", "write_layouts", "FILES"]

FILES = ("rsra_live.json", "rsra_compare.json")
_COLORS = {"p_dot": "#c23b3b", "q_dot": "#2d8a4e", "w_dot": "#3b7dd8", "v_dot": "#8a5cc2",
           "r_dot": "#d9822b"}
_CTRL = {"B1s": "b1s", "theta_C": "theta_c", "A1s": "a1s", "theta_TR": "theta_tr"}
_CCOL = {"B1s": "#3b7dd8", "theta_C": "#8a5cc2", "A1s": "#c23b3b", "theta_TR": "#2d8a4e"}
_TRUTH_INDEX = {"w_dot": 2, "p_dot": 3, "q_dot": 4}


def _plot(fl, title, series, **kw):
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=series, show_legend=True, legend_display="floating", is_synced=True,
        x_axis_val="timestamp", show_x_axis_labels=True, show_y_axis_labels=True, **kw))


def _row(fl, *panels, direction="row"):
    return fl.SplitContainer(direction=direction,
                             items=[fl.SplitItem(content=p) for p in panels])


def live_layout():
    """The ``rsra_live.json`` layout: a live run or a bag (foxglove-sdk ``Layout``)."""
    import foxglove.layouts as fl
    S = fl.PlotSeries
    accel = [_plot(fl, f"{ax} [{'ft/s^2' if ax == 'w_dot' else 'rad/s^2'}] sensed / truth", [
        S(value=f"/rsra/fuselage/accel.{ax}", label=f"{ax} sensed", color=_COLORS[ax]),
        S(value=f"/rsra/truth/accel.mean[{_TRUTH_INDEX[ax]}]", label=f"{ax} truth (step mean)",
          color="#555555", line_style="dashed")]) for ax in ("p_dot", "q_dot", "w_dot")]
    nrev = _plot(fl, "N/rev amplitude per revolution (truth); dashed: level at switch-on", [
        s for ax in ("p_dot", "q_dot", "w_dot") for s in (
            S(value=f"/rsra/live/nrev/truth.{ax}.n_rev", label=f"{ax} N/rev", color=_COLORS[ax],
              line_interpolation="step"),
            S(value=f"/rsra/live/nrev/truth.{ax}.before", label=f"{ax} at switch-on",
              color=_COLORS[ax], line_style="dashed", line_interpolation="step"))])
    two = _plot(fl, "2N/rev and sensed N/rev per revolution", [
        s for ax in ("p_dot", "q_dot", "w_dot") for s in (
            S(value=f"/rsra/live/nrev/truth.{ax}.two_n_rev", label=f"{ax} 2N/rev (truth)",
              color=_COLORS[ax], line_style="dotted", line_interpolation="step"),
            S(value=f"/rsra/live/nrev/sensed.{ax}.n_rev", label=f"{ax} N/rev (sensed)",
              color=_COLORS[ax], line_interpolation="step"))])
    cmds = _plot(fl, "swashplate commands [rad]: controller (solid), applied (dashed)", [
        s for c, f in _CTRL.items() for s in (
            S(value=f"/rsra/swashplate/vibration.{f}", label=f"{c} controller", color=_CCOL[c]),
            S(value=f"/rsra/swashplate/applied.{f}", label=f"{c} applied", color=_CCOL[c],
              line_style="dashed"))])
    cmd_nrev = _plot(fl, "controller N/rev command amplitude [rad] (limit: the authority)", [
        s for c in _CTRL for s in (
            S(value=f"/rsra/live/command_nrev.{c}.n_rev", label=f"{c} N/rev", color=_CCOL[c],
              line_interpolation="step"),
            S(value=f"/rsra/live/command_nrev.{c}.limit", label=f"{c} limit", color=_CCOL[c],
              line_style="dotted", line_interpolation="step"))])
    flags = fl.StateTransitionsPanel(title="controller", config=fl.StateTransitionsConfig(
        is_synced=True, paths=[
            fl.StateTransitionsSeries(value=f"/rsra/controller/status.{f}", label=f)
            for f in ("enabled", "saturated", "rate_limited", "stale")]))
    status = fl.RawMessagesPanel(title="live status (progress, frames dropped)",
                                 config=fl.RawMessagesConfig(topic_path="/rsra/live/status"))
    sim = fl.RawMessagesPanel(title="simulator status",
                              config=fl.RawMessagesConfig(topic_path="/rsra/sim/status"))
    link = fl.RawMessagesPanel(title="HIL link (with --hil)",
                               config=fl.RawMessagesConfig(topic_path="/rsra/live/link"))
    return fl.Layout(content=fl.TabContainer(tabs=[
        fl.TabItem(title="vibration", content=_row(
            fl, _row(fl, *accel, direction="column"), _row(fl, nrev, two, direction="column"))),
        fl.TabItem(title="control", content=_row(
            fl, _row(fl, cmds, cmd_nrev, direction="column"), _row(fl, flags, status, sim, link,
                                                                 direction="column"))),
        _stations_tab(fl),
    ]))


#: The elastic fuselage's stations (config/fuselage_modes.yaml order: StationAccel's arrays).
_STATIONS = ("pilot_seat", "copilot_seat", "cabin_floor_forward", "cabin_floor_aft",
             "tail_gearbox")
_SCOL = ("#c23b3b", "#d9822b", "#2d8a4e", "#3b7dd8", "#8a5cc2")


def _stations_tab(fl):
    """The station accelerometers (runs with the elastic fuselage on; empty otherwise)."""
    S = fl.PlotSeries
    plots = [_plot(fl, f"stations {ax} [ft/s^2] sensed", [
        S(value=f"/rsra/fuselage/stations.{ax}[{i}]", label=name, color=_SCOL[i])
        for i, name in enumerate(_STATIONS)]) for ax in ("z", "x", "y")]
    return fl.TabItem(title="stations", content=_row(fl, *plots, direction="column"))


def compare_layout():
    """The ``rsra_compare.json`` layout: runs ``/a`` and ``/b`` on shared axes."""
    import foxglove.layouts as fl
    S = fl.PlotSeries

    def ab(path, label, color):
        return [S(value=f"/a{path}", label=f"A {label}", color=color),
                S(value=f"/b{path}", label=f"B {label}", color=color, line_style="dashed")]
    nrev = [_plot(fl, f"{ax} N/rev per revolution (truth): A solid, B dashed",
                  ab(f"/rsra/live/nrev/truth.{ax}.n_rev", ax, _COLORS[ax]))
            for ax in ("p_dot", "q_dot", "w_dot")]
    accel = [_plot(fl, f"{ax} sensed: A solid, B dashed",
                   ab(f"/rsra/live/accel.sensed.{ax}", ax, _COLORS[ax]))
             for ax in ("p_dot", "q_dot", "w_dot")]
    cmd = _plot(fl, "controller commands [rad]: A solid, B dashed",
                [s for c in _CTRL for s in ab(f"/rsra/live/command.{c}", c, _CCOL[c])])
    cmd_nrev = _plot(fl, "controller N/rev command amplitude [rad]",
                     [s for c in _CTRL for s in ab(f"/rsra/live/command_nrev.{c}.n_rev", c, _CCOL[c])])
    return fl.Layout(content=_row(fl, _row(fl, *nrev, direction="column"),
                                  _row(fl, *accel, direction="column"),
                                  _row(fl, cmd, cmd_nrev, direction="column")))


def write_layouts(directory) -> list[Path]:
    """Write :data:`FILES` (the two layouts, as indented JSON) into ``directory``.

    Parameters
    ----------
    directory : str or Path
        Created (with parents) if missing; existing files are overwritten.

    Returns
    -------
    list of Path
        The files written.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    out = []
    import json
    for name, lay in zip(FILES, (live_layout(), compare_layout())):
        p = d / name
        p.write_text(json.dumps(json.loads(lay.to_json()), indent=1) + "\n")
        out.append(p)
    return out


if __name__ == "__main__":
    for p in write_layouts(sys.argv[1] if len(sys.argv) > 1 else "docs/foxglove"):
        print(p)
