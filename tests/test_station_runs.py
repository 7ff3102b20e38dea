"""Station accelerometers through a whole run: in process (bag written, read back, judged)
and over real DDS (the node graph's station topics equal the in-process run's, bit for bit),
and the bags of the default plants unchanged with the elastic fuselage off.
"""
import glob
import hashlib
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO

RSRA = [sys.executable, "-m", "rsra_tools.cli"]
#: sha256 of the in-process bags with the elastic fuselage off, the wall time zeroed: hover
#: 0.5 s (linear, the default plant; main before the elastic fuselage existed, 7c58c7f) and
#: hover_blade_element 0.1 s (re-recorded once the blade-element kernels dropped fastmath,
#: whose last bits depended on numba's compile path).
REFERENCE_BAGS = {
    ("hover", 0.5): "585ab09a353d9efb1197a2b12db7f2c7c3625244f4bef323e858b07938faff5f",
    ("hover_blade_element", 0.1):
        "52e10ee5411b2ea2af5c80cd83d46e0e4df3a851ad8ea5da9069414e6a4c02c9",
}
FLEX_LINEAR = "description: linear hover with the elastic fuselage\nduration_s: 1.5\n" \
              "seed: 3\nclock_mode: lockstep\nsimulator: {elastic_fuselage: {enabled: true}}\n"


@pytest.mark.parametrize("name,duration", list(REFERENCE_BAGS))
def test_feature_off_bags_are_todays(name, duration, tmp_path):
    """With the elastic fuselage off (the default) the bag is byte-identical to main's.

    Mutation: ``elastic_fuselage.enabled: true`` in config/simulator.yaml fails (new topics);
    the stations drawing their noise from the core's generator would fail it too once on."""
    from rsra_tools.runs.inproc import run_inproc, write_bag
    from rsra_tools.runs.scenario import load_scenario
    run = run_inproc(load_scenario(name, duration_s=duration))
    run.wall_s = 0.0
    write_bag(tmp_path / name, run)       # (the directory's name is inside the MCAP)
    (f,) = glob.glob(str(tmp_path / name / "*.mcap"))
    assert hashlib.sha256(open(f, "rb").read()).hexdigest() == REFERENCE_BAGS[(name, duration)]


@pytest.fixture(scope="module")
def flex_scenario(tmp_path_factory):
    p = tmp_path_factory.mktemp("sc") / "hover_flex_linear.yaml"
    p.write_text(FLEX_LINEAR)
    return p


def test_inproc_bag_round_trip_and_station_levels(flex_scenario, tmp_path):
    """The station truth read back from the bag is the run's, sample for sample, and
    ``analyze`` judges all five stations on three axes with the c.g. axes' fields; the
    pilot seat's z truth equals the c.g. truth moved by the lever arm plus the elastic part.

    Mutation: the station series reshaped station-major (``reshape(n, S, m)``) fails."""
    from rsra_tools.analysis import analyze
    from rsra_tools.analysis.report import markdown_report
    from rsra_tools.analysis.stations import station_series
    from rsra_tools.bag.read import read_run
    from rsra_tools.runs.inproc import run_inproc, write_bag
    from rsra_tools.runs.scenario import load_scenario
    run = run_inproc(load_scenario(str(flex_scenario)))
    write_bag(tmp_path / "bag", run)
    rd = read_run(tmp_path / "bag")
    w = []
    ss = station_series(rd, w)
    st = run.stations
    assert list(ss) == list(st.names) and not w
    M = st.truth.shape[1]
    for i, name in enumerate(st.names):
        for j, a in enumerate("xyz"):
            assert np.array_equal(ss[name].y[a].reshape(-1, M), st.truth[:, :, 3 * i + j])
    res = analyze(rd, before_s=0.5, settle_s=0.2, after_s=0.5)
    assert set(res["stations"]) == set(st.names)
    for e in res["stations"].values():
        assert set(e["axes"]) == {"x", "y", "z"}
        assert set(res["axes"]["w_dot"]) - {"sensed", "off_harmonic"} <= set(e["axes"]["z"])
    assert "## Vibration at every station (truth)" in markdown_report(res)


@pytest.mark.ros
def test_node_graph_station_topics_equal_in_process(flex_scenario, tmp_path):
    """``rsra run`` (real DDS, lockstep) records StationAccel and StationTruth equal to the
    in-process run's to the last bit, and its analysis reports every station.

    Mutation: ``fill_station_accel`` with x and y swapped fails."""
    from rsra_tools.bag.read import read_run
    runs = {}
    for label, extra in (("ros", []), ("inproc", ["--inproc"])):
        out = tmp_path / label
        p = subprocess.run([*RSRA, "run", "--scenario", str(flex_scenario), "--out", str(out),
                            "--json", *extra], capture_output=True, text=True, timeout=600,
                           cwd=REPO)
        assert p.returncode == 0, p.stderr[-3000:]
        runs[label] = (read_run(out / "bag"), json.loads(p.stdout))
    ros, inp = runs["ros"][0], runs["inproc"][0]
    for topic, fields in (("/rsra/fuselage/stations", ("x", "y", "z")),
                          ("/rsra/truth/stations", ("x", "y", "z", "mean"))):
        a, b = ros.topics[topic], inp.topics[topic]
        sb, ib = np.unique(b.fields["step"], return_index=True)
        steps = np.asarray(a.fields["step"])
        assert np.array_equal(np.unique(steps), sb), topic
        rows = ib[np.searchsorted(sb, steps)]
        for f in fields:
            assert np.array_equal(np.asarray(a.fields[f]), np.asarray(b.fields[f])[rows]), \
                (topic, f)
    analysis = json.loads((tmp_path / "ros" / "analysis.json").read_text())
    assert len(analysis["stations"]) == 5


_DUMP = """
import sys, numpy as np
from rsra_tools.runs.inproc import run_inproc
from rsra_tools.runs.scenario import load_scenario
r = run_inproc(load_scenario(sys.argv[1], duration_s=0.2))
np.savez(sys.argv[2], stations=r.stations is not None,
         **{f: getattr(r, f) for f in ("accel", "fuselage", "mbc", "applied", "truth_samples",
                                       "truth_mean")})
"""


def test_stations_on_leave_the_blade_element_plant_as_it_is(tmp_path):
    """The coupling is one-way: with the elastic fuselage on, the blade-element plant's c.g.
    sensed and truth streams are those of the run with it off, to the last bit (same seed;
    each run in a fresh process, as ``rsra run`` flies it).

    Mutation: the end-of-step hub loads through the kernel's ``derivative`` called directly
    from Python (compiled as an entry of its own before the plant's first step, it changes
    the plant step's last bits, fastmath) fails; so would any feedback of the modes."""
    p = tmp_path / "hover_be_flex.yaml"
    p.write_text("description: x\nduration_s: 0.2\nseed: 0\nclock_mode: lockstep\n"
                 "simulator: {plant: blade_element, elastic_fuselage: {enabled: true}}\n")
    out = {}
    for label, sc in (("on", str(p)), ("off", "hover_blade_element")):
        f = tmp_path / f"{label}.npz"
        r = subprocess.run([sys.executable, "-c", _DUMP, sc, str(f)], capture_output=True,
                           text=True, timeout=600, cwd=REPO)
        assert r.returncode == 0, r.stderr[-2000:]
        out[label] = np.load(f)
    assert bool(out["on"]["stations"]) and not bool(out["off"]["stations"])
    for k in ("accel", "fuselage", "mbc", "applied", "truth_samples", "truth_mean"):
        assert np.array_equal(out["on"][k], out["off"][k]), k
