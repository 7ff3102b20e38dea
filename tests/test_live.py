"""The live view (``rsra run --live``): a real Foxglove WebSocket client and a real browser.

* the online envelope recovers known N/rev and 2N/rev amplitudes revolution by revolution;
* ``rsra run --live`` (node graph, lockstep): serverInfo, advertisements with ROS 2
  schemas, real messages decoded with the advertised schema text, the derived N/rev channel
  equal to ``rsra analyze`` on the bag for the same revolution (1 %), the dashboard in
  headless Chromium showing p_dot's N/rev bar fall after switch-on (DOM values, screenshot);
* ``--inproc --live``: the same derived channel from the loop's arrays;
* bad input: a port in use (exit 2 before any node, the port named), a client that never
  reads (bounded server memory), a malformed client message (logged, ignored).
"""
import json
import math
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rosproc
from conftest import REPO

sys.path.insert(0, str(Path(__file__).resolve().parent / "helpers"))
from live_client import Chromium, FoxgloveCollector, chromium_path, free_port_pair  # noqa: E402

FIGURE = REPO / "docs" / "figures" / "live_dashboard.png"
AXES5 = ("w_dot", "p_dot", "q_dot", "v_dot", "r_dot")


# -- the envelope against theory ------------------------------------------------------------
def test_envelope_recovers_known_harmonics_per_revolution():
    from rsra_tools.live.envelope import ChannelEnvelope, RevolutionClock
    omega, nb, dt, m = 22.0, 5, 0.002, 8
    clock = RevolutionClock()
    clock.set_rotor(0.0, 0.3, omega, nb)
    env = ChannelEnvelope(clock, 1)
    w = nb * omega
    revs = []
    for k in range(600):                       # 1.2 s of "truth" steps of m points each
        t = k * dt + dt / m * (np.arange(m) + 0.5)
        a1 = 0.5 if t[0] < 0.6 else 0.05        # N/rev drops tenfold at 0.6 s
        y = 3.0 + 0.7 * t + a1 * np.cos(w * t + 0.4) + 0.2 * np.cos(2 * w * t - 1.0)
        revs += env.add(t, y[:, None])
    T = 2 * math.pi / omega
    assert [r.index for r in revs] == list(range(len(revs))) and len(revs) == int(1.2 // T)
    for r in revs:
        assert r.t0 == pytest.approx(r.index * T) and r.t1 == pytest.approx((r.index + 1) * T)
        if r.t1 <= 0.6 or r.t0 >= 0.6:
            want = 0.5 if r.t1 <= 0.6 else 0.05
            assert r.n_rev[0] == pytest.approx(want, rel=1e-9)
            assert r.two_n_rev[0] == pytest.approx(0.2, rel=1e-9)
            assert r.samples == pytest.approx(T / (dt / m), abs=1)


# -- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("taken", [0, 1])
def test_port_in_use_exits_2_naming_the_port_before_any_node(tmp_path, taken):
    p = free_port_pair()
    blocker = socket.socket()
    blocker.bind(("127.0.0.1", p + taken))
    blocker.listen()
    try:
        r = subprocess.run(["rsra", "run", "--live", "--live-port", str(p), "--duration", "0.5",
                            "--out", str(tmp_path / "run")], capture_output=True, text=True,
                           timeout=120, env=rosproc.ros_env())
    finally:
        blocker.close()
    assert r.returncode == 2, r.stderr
    assert f"port {p + taken} " in r.stderr and "--live-port" in r.stderr
    assert not (tmp_path / "run" / "logs").exists()     # no node was started


def _rss_mb(pid):
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


def _stalled_client(port):
    """A WebSocket client that subscribes to every channel and then never reads."""
    import base64
    import os
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.connect(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
               "Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n").encode())
    buf = b""
    while b"\r\n\r\n" not in buf:
        buf += s.recv(1)
    assert b" 101 " in buf.split(b"\r\n")[0]

    def frame():
        h = s.recv(2, socket.MSG_WAITALL)
        n = h[1] & 0x7F
        if n == 126:
            n = int.from_bytes(s.recv(2, socket.MSG_WAITALL), "big")
        elif n == 127:
            n = int.from_bytes(s.recv(8, socket.MSG_WAITALL), "big")
        return h[0] & 0x0F, s.recv(n, socket.MSG_WAITALL)
    while True:
        op, data = frame()
        if op == 1 and json.loads(data)["op"] == "advertise":
            chans = json.loads(data)["channels"]
            break
    sub = json.dumps({"op": "subscribe", "subscriptions": [
        {"id": i + 1, "channelId": c["id"]} for i, c in enumerate(chans)]}).encode()
    mask = os.urandom(4)
    head = bytes([0x81, 0x80 | 126]) + len(sub).to_bytes(2, "big")
    s.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(sub)))
    return s


def test_a_client_that_never_reads_costs_bounded_memory():
    port = free_port_pair()
    flood = subprocess.Popen(rosproc.python_helper("live_flood", port, 3.0, 16384),
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert flood.stdout.readline().strip() == "ready"
        client = _stalled_client(port)
        time.sleep(0.7)
        rss0 = _rss_mb(flood.pid)
        samples = []
        while flood.poll() is None and len(samples) < 4:
            time.sleep(0.5)
            samples.append(_rss_mb(flood.pid))
        counts = json.loads(flood.stdout.readline())
        flood.wait(20)
        client.close()
    finally:
        if flood.poll() is None:
            flood.kill()
    # GBs were offered to a subscribed client that read nothing; the server kept at most
    # its backlog (512 messages of 16 kB per client: 8 MB)
    print(f"stalled client: {counts['bytes_offered'] / 1e6:.0f} MB offered, server RSS "
          f"{rss0:.0f} MB -> max {max(samples):.0f} MB")
    assert counts["bytes_offered"] > 200e6, counts
    assert max(samples) - rss0 < 40, (rss0, samples)


# -- in-process: fed from the loop ------------------------------------------------------------
def test_inproc_live_derived_channel_matches_the_offline_fit_and_ignores_bad_client_input(
        tmp_path, caplog):
    from rsra_tools.analysis import harmonic_fit
    from rsra_tools.runs.inproc import run_inproc
    from rsra_tools.live.server import LiveServer
    from rsra_tools.runs.scenario import load_scenario
    sc = load_scenario("hover", duration_s=2.0)
    port = free_port_pair()
    srv = LiveServer("127.0.0.1", port, None, duration_s=2.0, step_rate_hz=sc.step_rate_hz,
                     limits=[0.035] * 4).start()
    col = FoxgloveCollector(f"ws://127.0.0.1:{port}", before_subscribe=[
        "{not json", b"\x07\x00garbage", json.dumps({"op": "subscribe", "subscriptions": "x"})])
    col.start()
    try:
        assert col.subscribed.wait(20), col.error
        time.sleep(0.3)
        with caplog.at_level("INFO"):
            run = run_inproc(sc, observer=srv.follow)
            srv.link({"state": "up", "latency_ms": 3.5})      # the --hil hook
            counts = srv.close()
        col.join(10)
    finally:
        srv.close() if srv._server is not None else None
    assert col.error is None, col.error
    # the malformed messages were answered with a status (and logged); the session went on
    warnings = [m for m in col.texts if m["op"] == "status"]
    assert len(warnings) >= 2 and all("Invalid" in m["message"] for m in warnings), col.texts
    assert counts["frames_in"] == run.steps
    truth = col.json("/rsra/live/nrev/truth")
    assert len(truth) >= 5 and col.messages["/rsra/fuselage/accel"]
    last = truth[-1]
    # the offline fit (the analysis's) over the same revolution of the truth series
    m = run.truth_samples.shape[1]
    dt = run.period_ns * 1e-9
    t = (np.arange(run.steps)[:, None] * dt + dt / m * (np.arange(m) + 0.5)).ravel()
    y = run.truth_samples.reshape(-1, 6)
    sel = (t >= last["t0"]) & (t < last["t1"])
    fit = harmonic_fit(t[sel], y[sel], 5 * run.omega[0], (1, 2), se=False)
    from rsra_common.interfaces import ACCEL_FIELDS
    for i, ax in enumerate(ACCEL_FIELDS):
        assert last[ax]["n_rev"] == pytest.approx(fit.amplitude[0][i], rel=1e-6)
    assert last["switched_on"] and last["p_dot"]["n_rev"] < 0.3 * last["p_dot"]["before"]
    assert col.json("/rsra/live/link") == [{"state": "up", "latency_ms": 3.5}]


# -- the node graph: rsra run --live ---------------------------------------------------------
@pytest.fixture(scope="module")
def live_run(tmp_path_factory):
    """``rsra run --live`` (lockstep node graph, 3 s) watched by a Foxglove client and, where
    Chromium is available, the dashboard in headless Chromium (DOM sampled during the run)."""
    tmp = tmp_path_factory.mktemp("live")
    port = free_port_pair()
    out = tmp / "run"
    domain = rosproc.next_domain_id()
    cmd = ["rsra", "run", "--live", "--live-port", str(port), "--duration", "3", "--no-analyze",
           "--out", str(out), "--domain-id", str(domain)]
    res = {"out": out, "dom": [], "browser": None, "port": port}
    # Started before the run, so that neither start-up competes with it: who reads the run's
    # topics, seen from DDS itself (another participant; it waits for the graph), and the
    # browser on a blank page (it loads the dashboard once the run serves it).
    probe = subprocess.Popen([sys.executable, str(rosproc.HELPERS / "graph_probe.py"),
                              *PROBED], stdout=subprocess.PIPE, text=True,
                             env=rosproc.ros_env(domain))
    browser = None
    if chromium_path():
        try:
            browser = Chromium("about:blank", tmp / "chromium")
        except Exception as exc:         # reported by the dashboard test
            res["browser"] = f"chromium did not start: {exc}"
    try:
        with rosproc.running(cmd, tmp / "run.log") as proc:
            assert proc.wait_for_output("dashboard http://", 120), proc.output()
            col = FoxgloveCollector(f"ws://127.0.0.1:{port}")
            col.start()
            if browser is not None:
                browser.navigate(f"http://127.0.0.1:{port + 1}/")
            deadline = time.monotonic() + 240
            while proc.popen.poll() is None and time.monotonic() < deadline:
                if browser is not None:
                    try:
                        res["dom"].append(browser.evaluate(DOM_JS))
                    except Exception:
                        pass
                time.sleep(0.25)
            if browser is not None:
                time.sleep(0.5)
                res["dom"].append(browser.evaluate(DOM_JS))
                FIGURE.parent.mkdir(parents=True, exist_ok=True)
                browser.screenshot(FIGURE)
            res["rc"] = proc.popen.wait(30)
            res["log"] = proc.output()
            col.join(15)
            res["readers"] = json.loads(probe.communicate(timeout=30)[0] or "null")
    finally:
        if browser is not None:
            browser.close()             # idempotent: also on a failed run
        if probe.poll() is None:
            probe.kill()
            probe.wait()
    res["col"] = col
    return res


DOM_JS = """(() => {
  const out = {switchOn: document.body.dataset.switchOn, progress: document.getElementById('pct').dataset.progress,
               closed: document.body.dataset.closed || '', traces: +(document.body.dataset.traceSamples || 0), axes: {}, cmd: {}};
  for (const r of document.querySelectorAll('[data-axis]'))
    out.axes[r.dataset.axis] = {nrev: r.dataset.nrev, before: r.dataset.before, switchedOn: r.dataset.switchedOn,
                                history: JSON.parse(r.dataset.history || '[]'), width: r.querySelector('.fill').style.width};
  for (const r of document.querySelectorAll('[data-control]')) out.cmd[r.dataset.control] = {nrev: r.dataset.nrev, limit: r.dataset.limit};
  return out; })()"""


def test_live_run_streams_ros_topics_with_schemas_and_the_derived_channels(live_run):
    from mcap_ros2._dynamic import generate_dynamic
    col = live_run["col"]
    assert live_run["rc"] == 0, live_run["log"][-3000:]
    assert col.error is None, col.error
    assert col.subprotocol == "foxglove.sdk.v1" and col.server_info["op"] == "serverInfo"
    ch = col.channels
    for topic in ("/rsra/fuselage/accel", "/rsra/truth/accel", "/rsra/fuselage/state",
                  "/rsra/rotor/state", "/rsra/swashplate/sas", "/rsra/swashplate/vibration",
                  "/rsra/swashplate/applied", "/rsra/controller/status", "/rsra/sim/status"):
        assert ch[topic]["encoding"] == "cdr" and ch[topic]["schemaEncoding"] == "ros2msg"
    for topic in ("/rsra/live/nrev/truth", "/rsra/live/nrev/sensed", "/rsra/live/command_nrev",
                  "/rsra/live/status"):
        assert ch[topic]["encoding"] == "json" and ch[topic]["schemaEncoding"] == "jsonschema"
    # real messages, decoded with the advertised schema text (an independent ROS 2 decoder)
    acc = ch["/rsra/fuselage/accel"]
    dec = generate_dynamic(acc["schemaName"], acc["schema"])[acc["schemaName"]]
    msgs = [dec(p) for _, p in col.messages["/rsra/fuselage/accel"]]
    assert len(msgs) > 500 and all(np.isfinite(m.p_dot) for m in msgs)
    steps = [m.step for m in msgs]
    assert steps == sorted(steps) and steps[-1] == 1499
    for (t, _), m in zip(col.messages["/rsra/fuselage/accel"], msgs):   # log time = sim time
        assert t == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
    # display-only topics are taken from DDS while a client wants them: this one does
    fus = ch["/rsra/fuselage/state"]
    fdec = generate_dynamic(fus["schemaName"], fus["schema"])[fus["schemaName"]]
    fsteps = [fdec(p).step for _, p in col.messages["/rsra/fuselage/state"]]
    assert len(fsteps) > 500 and fsteps[-1] == 1499, len(fsteps)
    assert len(col.messages["/rsra/swashplate/applied"]) > 500
    tr = ch["/rsra/truth/accel"]
    tmsg = generate_dynamic(tr["schemaName"], tr["schema"])[tr["schemaName"]](
        col.messages["/rsra/truth/accel"][-1][1])
    assert tmsg.points == 8 and len(tmsg.p_dot) == 8
    nrev = col.json("/rsra/live/nrev/truth")
    assert len(nrev) >= 8 and nrev[-1]["n_blades"] == 5
    status = col.json("/rsra/live/status")
    assert status[-1]["finished"] and status[-1]["progress"] == pytest.approx(1.0)
    assert "frames_dropped" in status[-1]
    assert "live: " in live_run["log"] and " dropped" in live_run["log"]


#: Topics whose DDS readers the live run's probe lists.
PROBED = ("/rsra/fuselage/accel", "/rsra/truth/accel", "/rsra/rotor/state",
          "/rsra/swashplate/vibration")


def test_live_view_adds_no_dds_reader_to_the_graph(live_run):
    # the recorder hosts the view and feeds it what it records: DDS sees the same readers
    # as without --live (a separate viewer node would be one more on every topic)
    readers = live_run["readers"]
    assert readers is not None
    assert readers["/rsra/truth/accel"] == ["rsra_recorder"], readers
    for topic in PROBED:
        assert "rsra_live" not in readers[topic] and readers[topic].count("rsra_recorder") == 1, \
            (topic, readers)
    assert "live: feed closed:" in (live_run["out"] / "logs" / "recorder.log").read_text()


def test_live_nrev_matches_rsra_analyze_on_the_bag_to_1pct(live_run):
    col = live_run["col"]
    last = {ch: col.json(f"/rsra/live/nrev/{ch}")[-1] for ch in ("truth", "sensed")}
    lt = last["truth"]
    # the server counts what it lost (lockstep never waits for it): a last revolution with a
    # step missing is compared all the same, the live fit then has fewer samples
    print("live counters:", col.json("/rsra/live/status")[-1])
    assert lt["switched_on"] and lt["switch_on_s"] == pytest.approx(1.0)
    # rsra analyze with its "after" window on the same revolution
    settle = lt["t0"] - lt["switch_on_s"]
    after = 1.5 * (lt["t1"] - lt["t0"])
    r = subprocess.run(["rsra", "analyze", str(live_run["out"] / "bag"), "--json",
                        "--settle", repr(settle), "--after", repr(after)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["judged_on"] == "truth"
    # the live node never stood in for the recorder: every step of every per-step topic
    for topic, n in res["messages"].items():
        assert n == 1500 or topic == "/rsra/sim/status", (topic, n)
    assert res["windows"]["after"] == pytest.approx([lt["t0"], lt["t1"]], abs=1e-9)
    for ax in AXES5:
        print(f"{ax}: live {lt[ax]['n_rev']:.6g}, rsra analyze {res['axes'][ax]['n_rev_after']:.6g}"
              f" (rel. diff {lt[ax]['n_rev'] / res['axes'][ax]['n_rev_after'] - 1:+.2e})")
        assert lt[ax]["n_rev"] == pytest.approx(res["axes"][ax]["n_rev_after"], rel=0.01), ax
        if last["sensed"]["revolution"] == lt["revolution"]:
            assert last["sensed"][ax]["n_rev"] == pytest.approx(
                res["axes"][ax]["sensed"]["n_rev_after"], rel=0.01), ax


def test_dashboard_in_chromium_shows_pdot_nrev_falling_after_switch_on(live_run):
    if not chromium_path():
        pytest.skip("no chromium on PATH (scripts/setup.sh installs Debian's chromium as root)")
    if live_run["browser"]:
        pytest.skip(live_run["browser"])
    dom = live_run["dom"]
    final = dom[-1]
    assert float(final["switchOn"]) == pytest.approx(1.0)
    assert float(final["progress"]) == pytest.approx(1.0) and final["traces"] > 100
    p = final["axes"]["p_dot"]
    before, now = float(p["before"]), float(p["nrev"])
    print(f"dashboard p_dot N/rev: {before:.4g} at switch-on -> {now:.4g} rad/s^2 "
          f"({20 * math.log10(now / before):.1f} dB); bar width {p['width']}")
    assert now < 0.2 * before, (before, now)
    hist = [a for t, a in p["history"] if t <= 1.0 + 1e-9]
    after = [a for t, a in p["history"] if t > 1.6]
    assert after and all(a < 0.2 * before for a in after)
    # seen falling while the run went on: a sample during the run with the bar still high
    during = [d for d in dom[:-1] if d and (d["axes"].get("p_dot") or {}).get("nrev")]
    assert hist or any(float(d["axes"]["p_dot"]["nrev"]) > 0.5 * before for d in during)
    cmd = final["cmd"]["A1s"]
    assert float(cmd["limit"]) == pytest.approx(0.035) and float(cmd["nrev"]) > 0
    assert FIGURE.stat().st_size > 10_000


def test_fast_decoders_agree_with_rosbags_on_every_encapsulation():
    """The live server's field readers against an independent deserializer (rosbags), on
    little- and big-endian CDR of real-shaped messages with odd-length strings."""
    from rsra_tools.bag.typestore import repo_typestore
    from rsra_tools.live import decode
    st = repo_typestore()
    T = st.types
    rng = np.random.default_rng(1)
    hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=3, nanosec=17),
                                   frame_id="cg_x")
    tr = T["rsra_msgs/msg/TruthAccel"](header=hdr, step=41, sample_period_s=0.00025, points=8,
                                       **{a: rng.normal(size=8) for a in
                                          ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot")},
                                       mean=rng.normal(size=6), velocity=rng.normal(size=6))
    rot = T["rsra_msgs/msg/RotorState"](header=hdr, step=41, azimuth=1.25, omega=22.0, n_blades=5,
                                        blade_flap=rng.normal(size=5), blade_flap_rate=rng.normal(size=5),
                                        mbc=rng.normal(size=5), mbc_rate=rng.normal(size=5))
    cmd = T["rsra_msgs/msg/SwashplateCommand"](header=hdr, step=41, source="vibration_controller",
                                               b1s=0.1, theta_c=-0.2, a1s=0.3, theta_tr=0.4,
                                               saturated=True, rate_limited=False, stale_hold=False)
    ctl = T["rsra_msgs/msg/ControllerStatus"](
        header=hdr, step=41, mode="rotor_and_filter", enabled=True, fade=0.5, filter_names=["a"],
        filter_states=np.zeros(1), saturated=False, rate_limited=False, stale=False,
        nonfinite_input=False, stale_events=0, nonfinite_events=0, compute_time_us=1.0)
    for ser in (st.serialize_cdr, lambda m, t: st.serialize_cdr(m, t, little_endian=False)):
        raw = bytes(ser(tr, "rsra_msgs/msg/TruthAccel"))
        step, stamp, sp, y = decode.truth_from_cdr(raw)
        assert (step, stamp, sp) == (41, 3_000_000_017, 0.00025)
        assert np.array_equal(y[:, 3], tr.p_dot) and np.array_equal(y[:, 0], tr.u_dot)
        assert decode.rotor_from_cdr(bytes(ser(rot, "rsra_msgs/msg/RotorState"))) == (
            41, 3_000_000_017, 1.25, 22.0, 5)
        s, _, u = decode.command_from_cdr(bytes(ser(cmd, "rsra_msgs/msg/SwashplateCommand")))
        assert s == 41 and list(u) == [0.1, -0.2, 0.3, 0.4]
        assert decode.enabled_from_cdr(bytes(ser(ctl, "rsra_msgs/msg/ControllerStatus")))[2] is True
    from rsra_common.cdr import CdrError
    with pytest.raises(CdrError):
        decode.truth_from_cdr(raw[:40])


def test_rsra_analyze_foxglove_writes_the_live_channels_beside_the_bag(live_run, tmp_path):
    """The derived-channel MCAP of a bag carries what the live view streamed (same values)."""
    from mcap.reader import make_reader
    bag = live_run["out"] / "bag"
    r = subprocess.run(["rsra", "analyze", str(bag), "--json", "--foxglove"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    fox = live_run["out"] / "foxglove.mcap"
    assert str(fox) in r.stderr
    with open(fox, "rb") as fh:
        got = {}
        for _, ch, msg in make_reader(fh).iter_messages():
            got.setdefault(ch.topic, []).append(json.loads(msg.data))
    live = live_run["col"].json("/rsra/live/nrev/truth")
    off = {m["revolution"]: m for m in got["/rsra/live/nrev/truth"]}
    assert set(off) >= {m["revolution"] for m in live}
    # a revolution the live node saw whole (a starved viewer may lose samples, by design)
    whole = [m for m in live if m["samples"] == off[m["revolution"]]["samples"]]
    assert len(whole) >= 0.7 * len(live), (len(whole), len(live))
    for m in whole:
        for ax in AXES5:
            assert off[m["revolution"]][ax]["n_rev"] == pytest.approx(m[ax]["n_rev"], rel=1e-9)
    assert got["/rsra/live/command_nrev"][-1]["A1s"]["n_rev"] > 0
    # the comparison flavour: every topic under the prefix, plus the per-step copies
    r = subprocess.run(["rsra", "analyze", str(bag), "--foxglove-prefix", "/a"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with open(live_run["out"] / "foxglove-a.mcap", "rb") as fh:
        topics = {ch.topic for _, ch, _ in make_reader(fh).iter_messages()}
    assert {"/a/rsra/live/nrev/truth", "/a/rsra/live/accel", "/a/rsra/live/command"} <= topics


def test_shipped_layouts_are_the_generated_ones_and_name_real_topics():
    from rsra_tools.live import derived, layouts, offline
    from rsra_tools.live.server import STREAMED
    d = REPO / "docs" / "foxglove"
    built = {n: json.loads(lay.to_json()) for n, lay in
             zip(layouts.FILES, (layouts.live_layout(), layouts.compare_layout()))}
    for name, want in built.items():
        assert json.loads((d / name).read_text()) == want, f"regenerate {name}: " \
            "python -m rsra_tools.live.layouts docs/foxglove"

    def paths(node):
        if isinstance(node, dict):
            for k, v in node.items():
                if k in ("value", "topicPath") and isinstance(v, str) and v.startswith("/"):
                    yield v
                else:
                    yield from paths(v)
        elif isinstance(node, list):
            for v in node:
                yield from paths(v)
    known = set(STREAMED) | set(derived.DERIVED_TOPICS)
    copies = set(derived.DERIVED_TOPICS) | {offline.ACCEL_COPY, offline.COMMAND_COPY}
    for p in paths(built["rsra_live.json"]):
        assert p.split(".")[0] in known, p
    for p in paths(built["rsra_compare.json"]):
        prefix, _, rest = p.partition("/rsra/")
        assert prefix in ("/a", "/b") and "/rsra/" + rest.split(".")[0] in copies, p
