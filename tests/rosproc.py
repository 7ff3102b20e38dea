"""Helpers for tests that run ROS 2 processes: isolated domains, guaranteed cleanup.

* ``ros_env()`` -- a copy of os.environ with a fresh ``ROS_DOMAIN_ID`` and
  localhost-only discovery, so concurrent tests (and other runs on the same
  machine) do not see each other's nodes.
* ``running(cmd, ...)`` -- context manager that starts a process in its own
  process group, logs its output to a file, and always stops it on exit
  (SIGINT, bounded wait, SIGTERM, SIGKILL), even when the test body fails; the
  process also gets a parent-death signal, so a SIGKILLed pytest leaves nothing
  behind (conftest.py turns SIGTERM/SIGHUP of pytest into KeyboardInterrupt, so
  the ``finally`` here runs for those as for Ctrl-C).
"""
import contextlib
import itertools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'
HELPERS = Path(__file__).resolve().parent / 'helpers'

_counter = itertools.count()


def domain_range():
    """``(first, count)`` of the domain ids this process may use: ``RSRA_DOMAIN_RANGE``
    (``first:count``, set per pytest-xdist worker by conftest so workers never share a
    domain), else 1..101."""
    from rsra_tools.runs.orchestrate import domain_range as _range
    return _range()


def next_domain_id():
    """A domain id unique within this pytest process (sequential within its range)."""
    first, count = domain_range()
    return first + (os.getpid() * 13 + next(_counter)) % count


def ros_env(domain_id=None, **extra):
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(next_domain_id() if domain_id is None else domain_id)
    # Kilted: ROS_AUTOMATIC_DISCOVERY_RANGE replaces the deprecated
    # ROS_LOCALHOST_ONLY (which only earns a deprecation warning), so drop it.
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)
    env.pop('ROS_STATIC_PEERS', None)
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env['PYTHONUNBUFFERED'] = '1'
    env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    from rsra_tools.runs.orchestrate import with_one_host_profile
    with_one_host_profile(env)      # as rsra run: the writers' heartbeat at 100 ms
    env.update({k: str(v) for k, v in extra.items()})
    return env


class Proc:
    """A started process whose merged stdout/stderr goes to ``log_path``."""

    def __init__(self, popen, log_path):
        self.popen = popen
        self.log_path = Path(log_path)

    @property
    def pid(self):
        return self.popen.pid

    def output(self):
        try:
            return self.log_path.read_text(errors='replace')
        except FileNotFoundError:
            return ''

    def wait_for_output(self, text, timeout=20.0):
        """True once ``text`` appears in the output; False on timeout or exit."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if text in self.output():
                return True
            if self.popen.poll() is not None:
                return text in self.output()
            time.sleep(0.05)
        return False

    def wait(self, timeout):
        return self.popen.wait(timeout=timeout)

    def interrupt(self, timeout=10.0):
        """SIGINT to the process; return its exit code (None if still running)."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
        try:
            return self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def kill_hard(self):
        """SIGINT, then SIGTERM, then SIGKILL to the whole process group."""
        for sig, wait in ((signal.SIGINT, 5.0), (signal.SIGTERM, 3.0), (signal.SIGKILL, 5.0)):
            if self.popen.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.popen.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.popen.wait(timeout=wait)
        # Anything else left in the group (children of the process).
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.popen.pid, signal.SIGKILL)


@contextlib.contextmanager
def running(cmd, log_path, env=None, cwd=None):
    """Start ``cmd``; yield a Proc; always stop it (and its group) afterwards."""
    log_path = Path(log_path)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    from rsra_tools.runs.orchestrate import spawn
    with open(log_path, 'wb') as log:
        popen = spawn(
            [str(c) for c in cmd], stdout=log, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL, env=env if env is not None else ros_env(),
            cwd=cwd)
    proc = Proc(popen, log_path)
    try:
        yield proc
    finally:
        proc.kill_hard()


def python_helper(name, *args):
    """Command line running tests/helpers/<name>.py with this interpreter."""
    return [sys.executable, str(HELPERS / f'{name}.py'), *map(str, args)]


def executable(pkg, exe):
    """The ament_python layout: install/<pkg>/lib/<pkg>/<exe>."""
    return INSTALL / pkg / 'lib' / pkg / exe
