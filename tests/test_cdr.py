"""CDR robustness: every plain encapsulation decodes; anything else is refused, counted, survived.

The big-endian XCDR1 bytes come from rosbags' serializer, the XCDR2 bytes from the small
independent encoder below (XCDR2 caps alignment at 4 bytes); the decoders under test are
rsra_common.interfaces' raw fast paths, the bag reader's layout walker and the recorder's
log-time reader, all on rsra_common.cdr.
"""
import json
import struct
import subprocess

import numpy as np
import pytest

import rosproc
from rsra_common import cdr
from rsra_common import interfaces as io

ENC_ID = {"CDR_BE": 0x0000, "CDR_LE": 0x0001, "CDR2_BE": 0x0006, "CDR2_LE": 0x0007}


class _Enc:
    """Minimal plain-struct CDR encoder (test-side, written from the XTypes rules)."""

    def __init__(self, name):
        self.o = ">" if name.endswith("BE") else "<"
        self.max_align = 4 if name.startswith("CDR2") else 8
        self.buf = bytearray(struct.pack(">H", ENC_ID[name]) + b"\0\0")

    def _pad(self, n):
        n = min(n, self.max_align)
        while (len(self.buf) - 4) % n:
            self.buf.append(0)

    def put(self, fmt, *v):
        self._pad(struct.calcsize(fmt[-1]))
        self.buf += struct.pack(self.o + fmt, *v)

    def string(self, s):
        b = s.encode() + b"\0"
        self.put("I", len(b))
        self.buf += b

    def doubles(self, xs):
        self.put("I", len(xs))
        for x in xs:
            self.put("d", x)

    def header(self, stamp_ns, frame):
        self.put("i", stamp_ns // 10**9)
        self.put("I", stamp_ns % 10**9)
        self.string(frame)


def accel_bytes(name, step, stamp_ns, a, frame="pilot_station"):
    e = _Enc(name)
    e.header(stamp_ns, frame)
    e.put("Q", step)
    for x in a:
        e.put("d", x)
    return bytes(e.buf)


def rotor_bytes(name, step, stamp_ns, mbc, rate, frame="rotor", n=5, azimuth=1.25):
    e = _Enc(name)
    e.header(stamp_ns, frame)
    e.put("Q", step)
    e.put("d", azimuth)
    e.put("d", 22.15)
    e.put("B", n)
    e.doubles([0.01 * i for i in range(n)])
    e.doubles([0.02 * i for i in range(n)])
    e.doubles(mbc)
    e.doubles(rate)
    return bytes(e.buf)


def test_test_encoder_agrees_with_rosbags_xcdr1():
    """The test-side encoder is right where an independent one exists (XCDR1, both orders)."""
    from rsra_tools.bag.read import repo_typestore
    store = repo_typestore()
    for name, little in (("CDR_LE", True), ("CDR_BE", False)):
        raw = rotor_bytes(name, 7, 14_000_000, [1, 2, 3, 4, 5], [6, 7, 8, 9, 10], frame="ab")
        msg = store.deserialize_cdr(raw, "rsra_msgs/msg/RotorState")
        assert store.serialize_cdr(msg, "rsra_msgs/msg/RotorState", little_endian=little) == raw


@pytest.mark.parametrize("name", sorted(ENC_ID))
@pytest.mark.parametrize("frame_len", [0, 1, 3, 4, 7, 8])
def test_raw_decoders_read_every_plain_encapsulation(name, frame_len):
    rng = np.random.default_rng(frame_len)
    a, mbc, rate = rng.normal(size=6), rng.normal(size=5), rng.normal(size=5)
    out = np.zeros(6)
    frame = "f" * frame_len
    assert io.accel_from_cdr(accel_bytes(name, 2**40 + 3, 5_123_456_789, a, frame), out) \
        == (2**40 + 3, 5_123_456_789)
    assert out.tolist() == a.tolist()
    assert io.rotor_from_cdr(rotor_bytes(name, 9, 18_000_000, mbc, rate, frame), out) \
        == (9, 18_000_000)
    assert out.tolist() == [*mbc[:3], *rate[:3]]


def test_xcdr2_layout_really_differs():
    """Guard against a vacuous test: after a 7-char frame_id the body offset is 20, so the
    uint64 step is padded to 24 in XCDR1 and not padded in XCDR2."""
    assert len(accel_bytes("CDR_LE", 1, 0, np.zeros(6), "abcdefg")) == 4 + 20 + 4 + 8 + 48
    assert len(accel_bytes("CDR2_LE", 1, 0, np.zeros(6), "abcdefg")) == 4 + 20 + 8 + 48


@pytest.mark.parametrize("eid", sorted(cdr.REFUSED))
def test_other_encapsulations_are_refused_by_name(eid):
    raw = bytearray(accel_bytes("CDR_LE", 1, 2, np.zeros(6)))
    raw[0:2] = struct.pack(">H", eid)
    with pytest.raises(cdr.CdrError, match=cdr.REFUSED[eid]):
        io.accel_from_cdr(bytes(raw), np.zeros(6))
    with pytest.raises(cdr.CdrError):
        io.rotor_from_cdr(bytes(raw), np.zeros(6), strict=False)


def test_truncated_messages_are_refused():
    full = rotor_bytes("CDR_LE", 3, 6_000_000, [1, 2, 3], [4, 5, 6])
    for cut in (0, 3, 10, 20, 40, len(full) - 1):
        with pytest.raises(cdr.CdrError):
            io.rotor_from_cdr(full[:cut], np.zeros(6), strict=False)
    acc = accel_bytes("CDR2_BE", 3, 6_000_000, np.ones(6))
    with pytest.raises(cdr.CdrError):
        io.accel_from_cdr(acc[:-1], np.zeros(6))


def test_recorder_log_time_in_either_byte_order():
    from rsra_tools.bag.write import stamp_ns_from_cdr
    for name in ENC_ID:
        assert stamp_ns_from_cdr(accel_bytes(name, 1, 3_000_000_007, np.zeros(6))) \
            == 3_000_000_007
    raw = bytearray(accel_bytes("CDR_LE", 1, 3_000_000_007, np.zeros(6)))
    raw[1] = 0x03   # PL_CDR_LE: refused, so no guessed stamp
    assert stamp_ns_from_cdr(bytes(raw)) == 0


def test_bag_layout_walker_reads_big_endian():
    from rsra_tools.bag.cdr_layout import message_layout
    from rsra_tools.bag.typestore import repo_typestore
    raw = rotor_bytes("CDR_BE", 11, 22_000_000, [1.5, 2.5, 3.5], [4.5, 5.5, 6.5])
    fields, _ = message_layout(raw, "rsra_msgs/msg/RotorState", repo_typestore())
    f = {name: (off, dt, n) for name, off, dt, n in fields}
    off, dt, n = f["mbc"]
    assert np.frombuffer(raw, dt, n, off).tolist() == [1.5, 2.5, 3.5]
    off, dt, _ = f["step"]
    assert np.frombuffer(raw, dt, 1, off)[0] == 11


@pytest.mark.ros
def test_controller_node_survives_and_counts_crafted_messages(tmp_path):
    """Big-endian and CDR2 inputs are answered; PL_CDR and truncated ones are refused and
    counted; the node keeps running and answers the next good step."""
    env = rosproc.ros_env()
    mbc, rate, acc = [0.01, 0.02, -0.01, 0, 0], [0.1, 0.0, 0.0, 0, 0], [0.1] * 6
    period = 2_000_000

    def frame(step, name, answer, mangle=None):
        a = accel_bytes(name, step, step * period, acc)
        r = rotor_bytes(name, step, step * period, mbc, rate)
        if mangle:
            a, r = mangle(a), mangle(r)
        return {"step": step, "accel": a.hex(), "rotor": r.hex(), "answer": answer}

    pl = lambda b: b[:1] + b"\x03" + b[2:]          # noqa: E731 - PL_CDR_LE header
    frames = [frame(1, "CDR_LE", True), frame(2, "CDR_BE", True), frame(3, "CDR2_LE", True),
              frame(4, "CDR2_BE", True), frame(5, "CDR_LE", False, pl),
              frame(6, "CDR_LE", False, lambda b: b[:30]), frame(7, "CDR_LE", True)]
    (tmp_path / "frames.json").write_text(json.dumps(frames))
    ctl = [rosproc.executable("vibration_controller", "controller_node"), "--ros-args",
           "-p", "switch_on_time_s:=0.0"]
    with rosproc.running(ctl, tmp_path / "ctl.log", env=env) as node:
        assert node.wait_for_output("ready", timeout=60), node.output()
        p = subprocess.run(rosproc.python_helper("rawpub", tmp_path / "frames.json",
                                                 tmp_path / "out.json"),
                           env=env, capture_output=True, text=True, timeout=90)
        assert p.returncode == 0, p.stderr
        assert node.popen.poll() is None, node.output()      # survived
        answered = json.loads((tmp_path / "out.json").read_text())["answered"]
        rc = node.interrupt(timeout=15)
        log = node.output()
    assert answered == [1, 2, 3, 4, 7], (answered, log[-2000:])
    assert rc == 0, log
    assert "PL_CDR_LE" in log and "refused" in log
    assert "refused_messages=4 at exit" in log, log[-2000:]
