"""Are two recorded runs the same run? Message by message, MCAP log times aside (no rclpy).

Used to show that ``rsra run --hil netns`` (two hosts, DDS over UDP) records exactly what
the one-host run records for the same seed in lockstep.

Per topic, the raw CDR bytes of every message are compared in recorded order, after
collapsing adjacent byte-identical repeats (lockstep republishes step 0 until every peer
answered; how often depends on discovery, not on the run). Two kinds of content are wall
clock, not simulation, and are compared with those fields left out (decoded):

* ``/rsra/controller/status`` ``compute_time_us`` (the controller's step time);
* ``/rsra/sim/status`` ``latency_p99_us`` (tick lateness; 0 in lockstep anyway) and
  ``wall_s`` (the wall-clock seconds the run had taken).

``/rsra/sim/status`` is published on a wall-clock period, so which steps carry one depends
on pacing: it is compared on the steps both runs have. ``/clock`` carries only the
simulation time of each step and is compared as a set of distinct stamps.

    python -m rsra_tools.runs.samebag BAG_A BAG_B     # prints JSON; exit 0 iff the same
"""
from __future__ import annotations

import json
import sys

import numpy as np

__all__ = ["compare_bags", "WALL_FIELDS"]

#: Wall-clock fields per topic, left out of the comparison.
WALL_FIELDS = {"/rsra/controller/status": ("compute_time_us",),
               "/rsra/sim/status": ("latency_p99_us", "wall_s")}
_BY_STEP = ("/rsra/sim/status",)
_AS_SET = ("/clock",)


def _collapse(raws: list[bytes]) -> list[bytes]:
    out: list[bytes] = []
    for r in raws:
        if not out or r != out[-1]:
            out.append(r)
    return out


def _fields_equal(a, b, skip, ma, mb) -> list[str]:
    """Fields (but ``skip``) that differ between the rows ``ma`` of ``a`` and ``mb`` of ``b``."""
    bad = []
    for k in sorted(set(a.fields) | set(b.fields)):
        if k in skip:
            continue
        x, y = a.fields.get(k), b.fields.get(k)
        if x is None or y is None:
            bad.append(k)
            continue
        x, y = np.asarray(x)[ma], np.asarray(y)[mb]
        if x.shape != y.shape or not np.array_equal(x, y):
            bad.append(k)
    return bad


def compare_bags(bag_a, bag_b) -> dict:
    """Whether two bags hold the same run, topic by topic (the rules of the module doc).

    Parameters
    ----------
    bag_a, bag_b : path
        The two bags (anything :func:`rsra_tools.bag.read.read_raw` reads).

    Returns
    -------
    dict
        ``{"same": bool, "topics": {topic: {"messages": [n_a, n_b], "same": bool,
        "compared": how, ...}}}``: with ``why``, ``differing_fields``, ``distinct`` or
        ``first_difference`` where they apply.

    Raises
    ------
    BagError
        A bag that cannot be read (:func:`~rsra_tools.bag.read.read_raw`, ``read_run``).
    """
    from rsra_tools.bag.read import read_raw, read_run
    ra, ta, *_ = read_raw(bag_a)
    rb, tb, *_ = read_raw(bag_b)
    runs = None
    topics: dict = {}
    for t in sorted(set(ra) | set(rb)):
        e: dict = {"messages": [len(ra.get(t, [])), len(rb.get(t, []))]}
        if t not in ra or t not in rb or ta.get(t) != tb.get(t):
            e.update(same=False, why="topic or type missing in one bag")
        elif t in _AS_SET:
            e["same"] = set(ra[t]) == set(rb[t])
            e["compared"] = "distinct messages as a set"
        elif t in WALL_FIELDS:
            if runs is None:
                runs = (read_run(bag_a, topics=list(WALL_FIELDS)),
                        read_run(bag_b, topics=list(WALL_FIELDS)))
            a, b = runs[0].topics[t], runs[1].topics[t]
            sa, sb = np.asarray(a["step"]), np.asarray(b["step"])
            if t in _BY_STEP:
                common = np.intersect1d(sa, sb)
                # first message of each common step (a status may repeat a step)
                ma = np.unique(sa, return_index=True)[1][np.isin(np.unique(sa), common)]
                mb = np.unique(sb, return_index=True)[1][np.isin(np.unique(sb), common)]
                e["compared"] = f"{len(common)} common steps, without {WALL_FIELDS[t]}"
            else:
                ma, mb = np.arange(len(sa)), np.arange(len(sb))
                e["compared"] = f"every message, without {WALL_FIELDS[t]}"
            if len(ma) != len(mb) or len(ma) == 0:
                e.update(same=False, why=f"{len(ma)} vs {len(mb)} messages")
            else:
                bad = _fields_equal(a, b, WALL_FIELDS[t], ma, mb)
                e.update(same=not bad, differing_fields=bad)
        else:
            ca, cb = _collapse(ra[t]), _collapse(rb[t])
            e["distinct"] = [len(ca), len(cb)]
            e["compared"] = "CDR bytes in order"
            e["same"] = ca == cb
            if not e["same"]:
                n = min(len(ca), len(cb))
                first = next((i for i in range(n) if ca[i] != cb[i]), n)
                e["first_difference"] = first
        topics[t] = e
    return {"same": all(e["same"] for e in topics.values()), "topics": topics}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m rsra_tools.runs.samebag BAG_A BAG_B", file=sys.stderr)
        return 2
    r = compare_bags(*argv)
    print(json.dumps(r, indent=1))
    return 0 if r["same"] else 1


if __name__ == "__main__":
    sys.exit(main())
