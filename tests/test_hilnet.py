"""``rsra run --hil netns``: the rig and the flight computer in two real network namespaces.

Real namespaces, a real veth pair, DDS over UDP, real node processes. Skipped with the
reason where namespaces cannot be made (no CAP_NET_ADMIN, no iproute2). Each run is a few
seconds of simulated time.
"""
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time

import pytest

from conftest import REPO

pytestmark = pytest.mark.ros
RSRA = [sys.executable, "-m", "rsra_tools.cli"]
STEP_TOPICS = ("/clock", "/rsra/fuselage/accel", "/rsra/rotor/state", "/rsra/fuselage/state",
               "/rsra/swashplate/applied", "/rsra/truth/accel")


def _reason():
    from rsra_tools.runs.netns import unavailable_reason
    return unavailable_reason()


needs_netns = pytest.mark.skipif(bool(_reason()), reason=f"no network namespaces: {_reason()}")


def _rsra(*args, env, timeout=180):
    return subprocess.run([*RSRA, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=REPO, env=env)


def _namespaces() -> set:
    p = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    return {ln.split()[0] for ln in p.stdout.splitlines() if ln.strip()}


def _assert_nothing_left(hil: dict):
    left = _namespaces() & {hil["rig_ns"], hil["fc_ns"]}
    assert not left, f"namespaces left: {left}"
    links = subprocess.run(["ip", "-o", "link"], capture_output=True, text=True).stdout
    assert hil["rig_if"] not in links and hil["fc_if"] not in links, links


# ------------------------------------------------------------------ bad input
def test_bad_input_refused_by_name_before_any_namespace(tmp_path, ros_env):
    # one case per rule (the parsers' every case is test_parsers_against_hand_values)
    cases = [(["--hil", "cable"], "--hil"),
             (["--hil", "netns", "--link-fault", "down@2:1"], "--link-fault"),
             (["--hil", "netns", "--link-fault", "down@1:9"], "--link-fault"),     # run is 4 s
             (["--hil", "netns", "--link-rate", "0"], "--link-rate"),
             (["--hil", "netns", "--link-rate", "-5M"], "--link-rate"),
             (["--link-fault", "down@1:2"], "--link-fault")]                   # needs netns
    blocker = socket.create_server(("127.0.0.1", 0))       # a live port in use, on the host
    taken = blocker.getsockname()[1]
    cases.append((["--hil", "netns", "--live", "--live-port", str(taken)],
                  f"port {taken} on 127.0.0.1"))
    pids = []
    for i, (args, name) in enumerate(cases):
        out = tmp_path / f"r{i}"
        p = subprocess.Popen([*RSRA, "run", "--duration", "4", *args, "--out", str(out)],
                             cwd=REPO, env=ros_env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        _, err = p.communicate(timeout=60)
        pids.append(p.pid)
        assert p.returncode == 2 and name in err, (args, err[-1500:])
        assert "hil netns: rig" not in err, args                   # no namespace was made
        assert not out.exists() or not any(out.iterdir()), args   # nothing started
    blocker.close()
    if not _reason():   # (other tests' namespaces may exist meanwhile: only these pids')
        assert not [n for n in _namespaces() for pid in pids if n.startswith(f"rsra-hil-{pid}-")]


def test_parsers_against_hand_values():
    from rsra_common.config import ConfigError
    from rsra_tools.runs.hil import parse_link_fault, parse_link_rate
    assert parse_link_fault("down@3:4", 8.0) == (3.0, 4.0)
    assert parse_link_fault("down@0:8", 8.0) == (0.0, 8.0)
    assert parse_link_rate("2M") == 2e6 and parse_link_rate("500k") == 5e5
    assert parse_link_rate("1.5e6") == 1.5e6 and parse_link_rate("10Mbit") == 1e7
    for bad in ("down@4:3", "down@3:3", "down@3:8.5", "down@-1:2", "up@1:2", "down@a:b", "3:4"):
        with pytest.raises(ConfigError, match="--link-fault"):
            parse_link_fault(bad, 8.0)
    for bad in ("0", "-1", "-5M", "fast", "nan", "inf", "1e3"):
        with pytest.raises(ConfigError, match="--link-rate"):
            parse_link_rate(bad)
    import argparse
    from rsra_tools.runs.hil import plan_from_args
    with pytest.raises(ConfigError, match="--hil"):
        plan_from_args(argparse.Namespace(hil="netns", inproc=True), 4.0)


# ------------------------------------------------------------ two hosts, lockstep
@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """The same seed on two hosts (netns, --json) and on one host, 3 s lockstep."""
    if _reason():
        pytest.skip(f"no network namespaces: {_reason()}")
    import rosproc
    base = tmp_path_factory.mktemp("hil")
    ns = _rsra("run", "--hil", "netns", "--duration", "3", "--seed", "7", "--out",
               str(base / "netns"), "--json", env=rosproc.ros_env())
    assert ns.returncode == 0, ns.stderr[-3000:]
    one = _rsra("run", "--duration", "3", "--seed", "7", "--out", str(base / "one"),
                "--no-analyze", env=rosproc.ros_env())
    assert one.returncode == 0, one.stderr[-3000:]
    return base, json.loads(ns.stdout)


@needs_netns
def test_netns_lockstep_attenuates_like_one_host(pair):
    _, result = pair
    for ax in ("w_dot", "p_dot", "q_dot"):
        assert result["axes"][ax]["attenuation_db"] >= 40.0, (ax, result["axes"][ax])
    assert result["judged_on"] == "truth"


@needs_netns
def test_netns_bag_is_the_one_host_bag_and_nothing_is_left(pair):
    from rsra_tools.runs.samebag import compare_bags
    base, _ = pair
    cmp = compare_bags(base / "one" / "bag", base / "netns" / "bag")
    assert cmp["same"], {t: e for t, e in cmp["topics"].items() if not e["same"]}
    assert cmp["topics"]["/rsra/fuselage/accel"]["messages"] == [1500, 1500]
    hil = json.loads((base / "netns" / "run.json").read_text())["hil"]
    assert hil["mode"] == "netns" and hil["transport"].startswith("UDPv4")
    assert re.fullmatch(r"169\.254\.\d+\.\d+", hil["rig_addr"]) and hil["fc_addr"] != hil["rig_addr"]
    assert "<useBuiltinTransports>false</useBuiltinTransports>" in hil["profile"]
    assert hil["rig_addr"] in hil["profile"] and hil["fc_addr"] in hil["profile"]
    # every step's sensors went to the flight computer and its commands came back, over UDP
    bps = hil["bytes_per_step"]
    assert bps["steps"] == 1500 and bps["rig_to_fc"] > 500 and bps["fc_to_rig"] > 300, bps
    logs = (base / "netns" / "logs" / "controller.log").read_text()
    assert "ready" in logs
    _assert_nothing_left(hil)


@needs_netns
def test_lockstep_outage_is_a_pause_bag_unchanged(pair, ros_env):
    """The link pulled for 1 s in lockstep: the simulator waits for step k's command, the
    reliable writers repair what was lost once the link is back: the bag is the one-host
    bag, message for message."""
    from rsra_tools.runs.samebag import compare_bags
    base, _ = pair
    out = base / "outage"
    p = _rsra("run", "--hil", "netns", "--duration", "3", "--seed", "7", "--link-fault",
              "down@0.5:1.5", "--out", str(out), "--no-analyze", env=ros_env)
    assert p.returncode == 0, p.stderr[-3000:]
    hil = json.loads((out / "run.json").read_text())["hil"]
    ev = hil["link_events"]
    assert [e["link"] for e in ev] == ["down", "up"]
    assert ev[1]["run_time_s"] - ev[0]["run_time_s"] >= 0.9
    cmp = compare_bags(base / "one" / "bag", out / "bag")
    assert cmp["same"], {t: e for t, e in cmp["topics"].items() if not e["same"]}
    _assert_nothing_left(hil)


# ------------------------------------------------------------ real time, link pulled
@needs_netns
@pytest.mark.realtime
def test_realtime_outage_bag_complete_stale_handled_controller_back(tmp_path, ros_env):
    from rsra_tools.bag.read import read_run
    out = tmp_path / "rt"
    p = _rsra("run", "--hil", "netns", "--clock", "realtime", "--duration", "4.5", "--seed", "3",
              "--link-fault", "down@1.2:2.2", "--link-rate", "50M", "--out", str(out), "--json",
              env=ros_env)
    assert p.returncode == 0, p.stderr[-3000:]      # ended by itself
    result = json.loads(p.stdout)
    hil = json.loads((out / "run.json").read_text())["hil"]
    assert hil["tc"].startswith("tbf rate 50000000bit")
    t_down, t_up = (e["run_time_s"] for e in hil["link_events"])
    run = read_run(out / "bag")
    for t in STEP_TOPICS:                           # the rig's bag has every step (4.5 s)
        td = run.topics[t]
        if "step" in td.fields:
            assert set(td["step"].tolist()) == set(range(2250)), t
        else:
            assert len(set(td.t.tolist())) == 2250, t
    # the simulator decayed the silent sources (stale handling), counted in its status
    st = run.topics["/rsra/sim/status"]
    assert st["stale_commands"][-1] > 0
    # the controller's commands were missing on the rig during the outage, it faded on its
    # watchdog and re-locked after the link returned (how many of the outage's commands the
    # reliable writer still delivers late, after link-up, depends on timing: 253 to 500+
    # missing steps measured, so the count is no test)
    vib = run.topics["/rsra/swashplate/vibration"]
    assert len(set(vib["step"].tolist())) < 2250
    ctl = result["link_returned"]["controller"]
    assert ctl["fade_min_down_to_up_plus_1s"] == 0.0, ctl      # the watchdog faded
    out_ = result["link_returned"]["during_outage"]           # what the plant flew on
    assert out_["steps"] > 400 and out_["held_or_advanced_steps"] + out_["stale_fade_steps"] > 0
    assert out_["missed_command"] == "advance_nrev", out_
    assert ctl["relock_after_link_up_s"] is not None and ctl["relock_after_link_up_s"] > 0, ctl
    # ... and after the link returned (rediscovery) they come back, to the end of the run
    # (how many arrive in time is the machine's load: a figure for the report, not a test)
    late = vib["step"][vib.t > t_up + 0.5]
    assert len(late) > 50 and int(vib["step"].max()) >= 2200, (len(late), vib["step"].max())
    lr = result["link_returned"]
    assert lr["link_up_s"] == t_up and lr["window"][0] == pytest.approx(t_up + 1.0)
    assert lr["axes"]["w_dot"]["attenuation_db"] is not None
    _assert_nothing_left(hil)
    assert t_down < t_up


# ------------------------------------------------------------ the live view from the host
def _forwarder_pids(owner: int) -> list:
    """Live-view forwarder processes started by ``owner`` (their ``--owner`` argument)."""
    pids = []
    for d in os.listdir("/proc"):
        try:
            cmd = open(f"/proc/{d}/cmdline", "rb").read().split(b"\0") if d.isdigit() else []
        except OSError:
            continue
        if b"rsra_tools.runs.forward" in cmd and str(owner).encode() in cmd:
            pids.append(int(d))
    return pids


def _live_client():
    sys.path.insert(0, str(REPO / "tests" / "helpers"))
    import live_client
    return live_client


@needs_netns
def test_forwarder_reaches_a_live_server_in_the_rig_namespace_from_the_host(tmp_path):
    """Fast counterpart of the run below: the run's namespaces (netns.create), a real
    LiveServer started inside the rig's (``ip netns exec``, as the run starts its nodes),
    unreachable from the host until the forwarder is up; then a Foxglove client and an HTTP
    GET on the host get the stream and the page; stopped, nothing is left."""
    import urllib.request

    from mcap_ros2._dynamic import generate_dynamic
    from rsra_tools.runs import forward, netns
    lc = _live_client()
    port = lc.free_port_pair()
    link = netns.create()
    server = fp = None
    try:
        server = subprocess.Popen([*link.exec_prefix("rig"), sys.executable,
                                   str(REPO / "tests" / "helpers" / "live_in_netns.py"), str(port)],
                                  stdout=subprocess.PIPE, text=True)
        assert server.stdout.readline().strip() == "ready"
        with pytest.raises(ConnectionRefusedError):     # the namespace's 127.0.0.1, not ours
            socket.create_connection(("127.0.0.1", port), timeout=5).close()
        fp = forward.start("127.0.0.1", {port: port, port + 1: port + 1},
                           tmp_path / "forward.log", netns=link.rig_ns)
        col = lc.FoxgloveCollector(f"ws://127.0.0.1:{port}", topics={"/rsra/fuselage/accel"},
                                   connect_timeout=10)
        col.start()
        page = urllib.request.urlopen(f"http://127.0.0.1:{port + 1}/", timeout=10).read()
        deadline = time.monotonic() + 10
        while len(col.messages.get("/rsra/fuselage/accel", [])) < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
        server.terminate()          # the server closes the WebSocket: the client sees it
        server.wait(10)
        col.join(10)
    finally:
        if server is not None and server.poll() is None:
            server.kill()
        counters = fp.stop() if fp is not None else None
        link.remove()
    assert b"<html" in page[:200].lower() and f'content="{port}"'.encode() in page
    assert col.error is None and col.subprotocol == "foxglove.sdk.v1", col.error
    assert col.server_info["op"] == "serverInfo" and "/rsra/fuselage/accel" in col.channels
    acc = col.channels["/rsra/fuselage/accel"]
    dec = generate_dynamic(acc["schemaName"], acc["schema"])[acc["schemaName"]]
    steps = [dec(p).step for _, p in col.messages["/rsra/fuselage/accel"]]
    assert len(steps) >= 20 and steps == sorted(steps), steps[:40]
    assert counters["connections"] == 2 and counters["active"] == 0, counters
    assert fp.popen.poll() is not None and not _forwarder_pids(os.getpid())
    _assert_nothing_left(link.describe())


@needs_netns
@pytest.mark.slow
def test_a_stalled_client_on_the_host_costs_bounded_memory_on_both_sides(tmp_path):
    """A WebSocket client on the host that subscribes to everything and never reads, through
    the forwarder, to a live server in the rig's namespace offering as fast as it can: the
    forwarder holds back (its RSS flat), the server keeps its bounded backlog (its RSS flat).
    Fast counterparts: tests/test_forward.py and tests/test_live.py (``never_reads``)."""
    import rosproc
    from rsra_tools.runs import forward, netns
    from test_live import _rss_mb, _stalled_client
    port = _live_client().free_port_pair()
    link = netns.create()
    flood = fp = client = None
    try:
        flood = subprocess.Popen([*link.exec_prefix("rig"),
                                  *rosproc.python_helper("live_flood", port, 3.0, 16384)],
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        assert flood.stdout.readline().strip() == "ready"
        fp = forward.start("127.0.0.1", {port: port}, tmp_path / "f.log", netns=link.rig_ns)
        client = _stalled_client(port)
        time.sleep(0.7)
        rss0 = _rss_mb(flood.pid), _rss_mb(fp.popen.pid)
        peak = list(rss0)
        while flood.poll() is None:
            time.sleep(0.3)
            try:
                peak = [max(peak[0], _rss_mb(flood.pid)), max(peak[1], _rss_mb(fp.popen.pid))]
            except (OSError, RuntimeError):
                break
        counts = json.loads(flood.stdout.readline())
    finally:
        if client is not None:
            client.close()
        if flood is not None and flood.poll() is None:
            flood.kill()
        fc = fp.stop() if fp is not None else None
        link.remove()
    print(f"stalled client on the host: {counts['bytes_offered'] / 1e6:.0f} MB offered; server "
          f"RSS {rss0[0]:.0f} -> max {peak[0]:.0f} MB, forwarder {rss0[1]:.1f} -> max "
          f"{peak[1]:.1f} MB, {fc['bytes_to_client'] / 1e6:.1f} MB passed on")
    assert counts["bytes_offered"] > 100e6, counts
    assert peak[0] - rss0[0] < 40 and peak[1] - rss0[1] < 8, (rss0, peak)
    _assert_nothing_left(link.describe())


_PDOT_JS = """(() => { const r = document.querySelector('[data-axis="p_dot"]');
  return {nrev: r.dataset.nrev, before: r.dataset.before,
          progress: document.getElementById('pct').dataset.progress}; })()"""


@needs_netns
@pytest.mark.slow
def test_live_view_of_a_netns_run_is_reached_from_the_host_and_nothing_is_left(tmp_path):
    """``rsra run --live --hil netns``: the live server is in the rig's namespace; a real
    Foxglove client and an HTTP GET, both on the host at the printed addresses, get the
    stream and the dashboard page through the forwarder; afterwards nothing is left."""
    import stat
    import urllib.request

    import rosproc
    from mcap_ros2._dynamic import generate_dynamic
    lc = _live_client()
    FoxgloveCollector = lc.FoxgloveCollector
    port = lc.free_port_pair()
    out = tmp_path / "run"
    cmd = [*RSRA, "run", "--live", "--hil", "netns", "--live-port", str(port), "--duration",
           "3", "--no-analyze", "--out", str(out)]
    browser, dom = None, None
    with rosproc.running(cmd, tmp_path / "run.log", cwd=REPO) as proc:
        assert proc.wait_for_output("dashboard http://", 120), proc.output()
        assert f"ws://127.0.0.1:{port}" in proc.output() and "forwarded" in proc.output()
        col = FoxgloveCollector(f"ws://127.0.0.1:{port}")     # every channel
        col.start()
        page = urllib.request.urlopen(f"http://127.0.0.1:{port + 1}/", timeout=20).read()
        if lc.chromium_path():      # the dashboard in a browser on the host, where there is one
            browser = lc.Chromium(f"http://127.0.0.1:{port + 1}/", tmp_path / "chromium")
        rc = proc.popen.wait(120)
        log = proc.output()
        col.join(15)
        if browser is not None:
            time.sleep(0.5)
            dom = browser.evaluate(_PDOT_JS)
            browser.close()
    assert rc == 0, log[-3000:]
    if dom is not None:             # its WebSocket too went through the forwarder
        print(f"dashboard on the host: p_dot N/rev {dom['before']} at switch-on -> {dom['nrev']}")
        assert float(dom["progress"]) == pytest.approx(1.0)
        assert float(dom["nrev"]) < 0.2 * float(dom["before"]), dom
    assert b"<html" in page[:200].lower() and f'content="{port}"'.encode() in page
    assert col.error is None, col.error
    assert col.subprotocol == "foxglove.sdk.v1" and col.server_info["op"] == "serverInfo"
    for topic in ("/rsra/fuselage/accel", "/rsra/truth/accel", "/rsra/rotor/state",
                  "/rsra/live/nrev/truth", "/rsra/live/status"):
        assert topic in col.channels, sorted(col.channels)
    acc = col.channels["/rsra/fuselage/accel"]
    dec = generate_dynamic(acc["schemaName"], acc["schema"])[acc["schemaName"]]
    msgs = [dec(p) for _, p in col.messages.get("/rsra/fuselage/accel", [])]
    steps = [m.step for m in msgs]      # (the live node may lose a few best-effort samples)
    assert len(steps) > 500 and steps == sorted(steps) and steps[-1] <= 1499, len(steps)
    assert col.json("/rsra/live/status")[-1]["progress"] > 0.5
    hil = json.loads((out / "run.json").read_text())["hil"]
    fw = hil["live_forward"]
    assert fw["listen_host"] == "127.0.0.1" and fw["netns"] == hil["rig_ns"]
    assert [p["host_port"] for p in fw["ports"]] == [port, port + 1] and fw["exit_code"] == 0
    c = fw["counters"]
    total = sum(len(v) for v in col.messages.values())
    print(f"live view from the host through the forwarder: {total} messages on "
          f"{len(col.messages)} channels, {len(msgs)} accel messages decoded, "
          f"{c['connections']} connections, {c['bytes_to_client']} B to the clients, "
          f"forwarder CPU {c['cpu_s']} s, peak RSS {c['peak_rss_kb'] / 1024:.1f} MB")
    assert c["connections"] >= 2 and c["active"] == 0 and c["bytes_to_client"] > 10**4, c
    # nothing left: namespaces, veth, the forwarder, any socket file in the run directory
    _assert_nothing_left(hil)
    assert not _forwarder_pids(proc.popen.pid)
    socks = [p for p in out.rglob("*") if stat.S_ISSOCK(p.lstat().st_mode)]
    assert not socks, socks
    for p in (port, port + 1):      # nothing listens on the host's ports any more
        with pytest.raises(ConnectionRefusedError):
            socket.create_connection(("127.0.0.1", p), timeout=5).close()
    from rsra_tools.live.server import check_ports      # and a next run may take them at once
    check_ports("127.0.0.1", {"ws": port, "dashboard": port + 1})


# ------------------------------------------------------------ nothing left behind
def _node_pids(out) -> list:
    key = str(out).encode()
    pids = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            cmd = open(f"/proc/{d}/cmdline", "rb").read()
            state = open(f"/proc/{d}/stat").read().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if key in cmd and b"--ros-args" in cmd and state != "Z":
            pids.append(int(d))
    return pids


#: How long the nodes may take to stop once their parent is gone. Each node gets SIGTERM at
#: once (parent-death signal, parent watch) and stops in order: the simulator publishes its last
#: step and waits for the readers' acknowledgements, the recorder (``stop_drain_s`` 0 under
#: ``rsra run``) finalizes the bag and stops its live server, each Python process tears down
#: its DDS participant. Measured at load 7 (a SIGKILL of `rsra run --hil netns --live` mid-run, 3 runs): SAS gone after
#: 1.4-1.6 s, simulator and controller 2.1-2.6 s, recorder 3.3-4.3 s. The former 5-s window
#: failed 1 run in 4 under CI load with nothing left behind afterwards; the window is a
#: margin over that measurement, not a promise of the code. Mutation: no parent-death signal
#: and no parent watch leaves every node running and fails this after any window.
STOP_BOUND_S = 10.0


def _cmdline(pid: int) -> str:
    try:
        return open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode()[-120:]
    except OSError:
        return "(gone)"


@needs_netns
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_signal_mid_run_leaves_no_node_namespace_or_veth(tmp_path, ros_env, sig):
    out = tmp_path / "run"
    # SIGKILL with the live view: its forwarder too must go (SIGTERM ends through the same
    # `finally` as a normal end, which the --live run test covers)
    live = ["--live", "--live-port", str(_live_client().free_port_pair())] \
        if sig == signal.SIGKILL else []
    proc = subprocess.Popen([*RSRA, "run", "--hil", "netns", "--duration", "60", "--out",
                             str(out), "--no-analyze", *live], cwd=REPO, env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        log = out / "logs" / "simulator.log"
        deadline = time.monotonic() + 90
        while not (log.exists() and "running" in log.read_text(errors="replace")):
            assert proc.poll() is None, proc.communicate()[1][-2000:]
            assert time.monotonic() < deadline, "graph did not start"
            time.sleep(0.1)
        mine = {n for n in _namespaces() if n.startswith(f"rsra-hil-{proc.pid}-")}
        assert len(mine) == 2, _namespaces()
        # the four nodes, and the live node where it is one of its own
        assert len(_node_pids(out)) == 4 + (out / "logs" / "live.log").exists()
        assert len(_forwarder_pids(proc.pid)) == (1 if live else 0)
        proc.send_signal(sig)
        t0 = time.monotonic()
        while ((_node_pids(out) or mine & _namespaces() or _forwarder_pids(proc.pid))
               and time.monotonic() - t0 < STOP_BOUND_S):
            time.sleep(0.05)
        left_nodes, left_ns = _node_pids(out), mine & _namespaces()
        left_fw = _forwarder_pids(proc.pid)
        names = {pid: _cmdline(pid) for pid in left_nodes + left_fw}
        for pid in left_nodes + left_fw:
            os.kill(pid, signal.SIGKILL)
        assert not left_nodes and not left_ns and not left_fw, \
            (f"after {STOP_BOUND_S:g} s: nodes/forwarder {names}, namespaces {left_ns}")
        proc.wait(60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    if sig == signal.SIGTERM:
        assert proc.returncode == 128 + sig
        assert (out / "bag" / "metadata.yaml").is_file()


@needs_netns
def test_next_run_sweeps_stale_namespaces_by_owner():
    """A namespace whose owner is gone is removed; one whose owner lives is kept."""
    from rsra_tools.runs import netns
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = f"{netns.PREFIX}{dead.pid}-1-0-rig"
    live = f"{netns.PREFIX}{os.getpid()}-{netns._start_time(os.getpid())}-99-rig"
    recycled = f"{netns.PREFIX}{os.getpid()}-1-98-fc"        # our pid, another start time
    for n in (stale, live, recycled):
        subprocess.run(["ip", "netns", "add", n], check=True)
    try:
        removed = netns.sweep_stale()
        assert stale in removed and recycled in removed and live not in removed
        assert live in _namespaces() and not {stale, recycled} & _namespaces()
    finally:
        for n in (stale, live, recycled):
            subprocess.run(["ip", "netns", "del", n], capture_output=True)
