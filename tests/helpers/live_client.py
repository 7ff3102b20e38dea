"""Test clients of the live view: a Foxglove WebSocket collector and a headless Chromium.

:class:`FoxgloveCollector` is a real client of the foxglove-sdk protocol (subprotocol
``foxglove.sdk.v1``, websockets' sync client) on its own thread: it records serverInfo and
the advertisements, subscribes to the given topics and keeps every message until the server
closes. :class:`Chromium` starts Debian's ``chromium`` headless with a DevTools port and
evaluates JavaScript / takes screenshots over the DevTools protocol (websockets again).
"""
import base64
import json
import shutil
import struct
import subprocess
import threading
import time
import urllib.request
from pathlib import Path

from rsra_tools.live.server import free_port_pair  # noqa: F401  (the tests take it from here)

SUBPROTOCOL = "foxglove.sdk.v1"


class FoxgloveCollector(threading.Thread):
    """Connects (retrying until ``connect_timeout``), subscribes to ``topics`` (None: all)."""

    def __init__(self, url, topics=None, connect_timeout=60.0, before_subscribe=()):
        super().__init__(daemon=True)
        self.url, self.topics, self.connect_timeout = url, topics, connect_timeout
        self.before_subscribe = list(before_subscribe)   # raw frames sent before subscribing
        self.server_info = None
        self.channels = {}            # topic -> advertised channel dict
        self.messages = {}            # topic -> [(log_time_ns, payload bytes)]
        self.texts = []               # every JSON op received after the advertisement
        self.error = None
        self.connected = threading.Event()
        self.subscribed = threading.Event()

    def run(self):
        from websockets.sync.client import connect
        deadline = time.monotonic() + self.connect_timeout
        ws = None
        while ws is None:
            try:
                ws = connect(self.url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=5)
            except OSError:
                if time.monotonic() > deadline:
                    self.error = f"could not connect to {self.url}"
                    return
                time.sleep(0.1)
        self.subprotocol = ws.subprotocol
        self.connected.set()
        subs = {}
        try:
            with ws:
                self._read(ws, subs)
        except Exception as exc:  # a closed connection ends the run
            if "ConnectionClosed" not in type(exc).__name__:
                self.error = repr(exc)

    def _read(self, ws, subs):
        if True:
            for raw in ws:
                if isinstance(raw, str):
                    m = json.loads(raw)
                    if m["op"] == "serverInfo":
                        self.server_info = m
                    elif m["op"] == "advertise":
                        new = []
                        for c in m["channels"]:
                            self.channels[c["topic"]] = c
                            if self.topics is None or c["topic"] in self.topics:
                                sid = len(subs) + 1
                                subs[sid] = c["topic"]
                                new.append({"id": sid, "channelId": c["id"]})
                        for frame in self.before_subscribe:
                            ws.send(frame)
                        self.before_subscribe = []
                        if new:
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                            self.subscribed.set()
                    else:
                        self.texts.append(m)
                    continue
                op, sid, t = struct.unpack_from("<BIQ", raw)
                if op == 1 and sid in subs:
                    self.messages.setdefault(subs[sid], []).append((t, bytes(raw[13:])))

    def json(self, topic):
        return [json.loads(p) for _, p in self.messages.get(topic, [])]


def chromium_path():
    return shutil.which("chromium") or shutil.which("chromium-browser")


class Chromium:
    """Headless Chromium on ``url`` with a DevTools connection to its page."""

    def __init__(self, url, profile: Path, size=(1280, 980)):
        exe = chromium_path()
        self.proc = subprocess.Popen(
            [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-extensions", "--disable-background-networking", "--mute-audio",
             f"--user-data-dir={profile}", "--remote-debugging-port=0",
             f"--window-size={size[0]},{size[1]}", url],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port_file = Path(profile) / "DevToolsActivePort"
        deadline = time.monotonic() + 30
        while not (port_file.exists() and port_file.read_text().strip()):
            if time.monotonic() > deadline or self.proc.poll() is not None:
                self.close()
                raise RuntimeError("chromium did not start its DevTools endpoint")
            time.sleep(0.05)
        port = int(port_file.read_text().split()[0])
        page = None
        while page is None and time.monotonic() < deadline:
            targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
            page = next((t for t in targets if t.get("type") == "page"), None)
            time.sleep(0.05)
        from websockets.sync.client import connect
        self.ws = connect(page["webSocketDebuggerUrl"], max_size=None).__enter__()
        self._id = 0

    def _call(self, method, **params):
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            m = json.loads(self.ws.recv(timeout=30))
            if m.get("id") == self._id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m["result"]

    def navigate(self, url):
        """Load ``url`` in the page (start the browser early on about:blank, then this)."""
        self._call("Page.navigate", url=url)

    def evaluate(self, expression):
        r = self._call("Runtime.evaluate", expression=expression, returnByValue=True)
        return r["result"].get("value")

    def screenshot(self, path: Path):
        r = self._call("Page.captureScreenshot", format="png")
        Path(path).write_bytes(base64.b64decode(r["data"]))

    def close(self):
        try:
            self.ws.close()
        except Exception:
            pass
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)
