# SPDX-License-Identifier: MIT
"""quatd under strace, through a session that takes its main paths (a config file, a replay
and a serial device on a pseudo-terminal, Unix and TCP clients in every encoding, poll, status,
SIGHUP, the state file, SIGTERM): every system call it makes, every socket address family it
opens and every memory mapping it asks for must be allowed by the sandbox of
daemon/systemd/quatd.service (SystemCallFilter=, RestrictAddressFamilies=,
MemoryDenyWriteExecute=). The unit cannot be started under a real service manager here, so
this checks the same rules offline: a filtered call would fail with EPERM in the service.
Environment: QUATD_PATH, QUATCTL_PATH, QUATD_SOURCE_DIR. Every wait is bounded."""

import os
import re
import socket
import subprocess
import sys
import tempfile
import time
import unittest

SOURCE_DIR = os.environ["QUATD_SOURCE_DIR"]
QUATD = os.environ["QUATD_PATH"]
QUATCTL = os.environ["QUATCTL_PATH"]
UNIT = os.path.join(SOURCE_DIR, "daemon", "systemd", "quatd.service")
LOG = os.path.join(SOURCE_DIR, "data", "broad_21_fast_combined_30-60s.csv")
sys.path.insert(0, os.path.join(SOURCE_DIR, "client", "python"))
from quatd_client import Client  # noqa: E402


def unit_settings(path):
    """Key → list of values of the [Service] section (repeated keys accumulate)."""
    out, section = {}, None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            if line.startswith("["):
                section = line
                continue
            if section == "[Service]" and "=" in line:
                k, v = line.split("=", 1)
                out.setdefault(k, []).append(v)
    return out


def syscall_groups():
    """@group → its members (syscalls and @groups) as systemd-analyze lists them."""
    text = subprocess.run(["systemd-analyze", "syscall-filter"], check=True,
                          capture_output=True, text=True).stdout
    groups, current = {}, None
    for line in text.splitlines():
        if line.startswith("@"):
            current = line.strip()
            groups[current] = set()
        elif current and line.strip() and not line.strip().startswith("#"):
            groups[current].add(line.strip())
    return groups


def expand(names, groups):
    out = set()
    for n in names:
        out |= expand(groups[n], groups) if n.startswith("@") else {n}
    return out


def allowed_syscalls(settings, groups):
    """SystemCallFilter= as systemd applies it: the first (allow) list, minus every ~list."""
    allowed = None
    for value in settings["SystemCallFilter"]:
        deny = value.startswith("~")
        names = expand(value.lstrip("~").split(), groups)
        if allowed is None:
            assert not deny, "the unit's first SystemCallFilter= is expected to be an allow list"
            allowed = names
        elif deny:
            allowed -= names
        else:
            allowed |= names
    return allowed


def wait_for(pred, seconds, what):
    until = time.monotonic() + seconds
    while not pred():
        if time.monotonic() > until:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


class Session:
    """A process under strace -f, its output in a temporary directory."""

    def __init__(self, tmp, name, args):
        self.trace = os.path.join(tmp, name + ".strace")
        self.log = open(os.path.join(tmp, name + ".log"), "w")
        self.proc = subprocess.Popen(["strace", "-f", "-qq", "-o", self.trace, *args],
                                     stdout=self.log, stderr=subprocess.STDOUT)

    def child(self):
        """The traced process (strace's child): signals go to it, not to strace."""
        path = f"/proc/{self.proc.pid}/task/{self.proc.pid}/children"

        def children():
            with open(path) as f:
                return f.read().split()

        wait_for(children, 10, "strace's child")
        return int(children()[0])

    def signal(self, sig):
        os.kill(self.child(), sig)

    def stop(self):
        # quatd itself must never outlive the test: a daemon left reconnecting to a /dev/pts
        # path would read the ptys that later tests create under the same number.
        child = None
        if self.proc.poll() is None:
            try:
                child = self.child()
                os.kill(child, 15)
            except (AssertionError, ProcessLookupError, FileNotFoundError):
                self.proc.terminate()
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                if child is not None:
                    try:
                        os.kill(child, 9)
                    except ProcessLookupError:
                        pass
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def exercise(tmp, name, uri, extra=()):
    """Runs quatd on `uri` under strace through every client path; returns its trace file."""
    sock = os.path.join(tmp, name + ".sock")
    port = free_port()
    config = os.path.join(tmp, name + ".toml")
    with open(config, "w") as f:
        f.write(f'[source]\nuri = "{uri}"\n[socket]\npath = "{sock}"\nlisten = "127.0.0.1:{port}"\n'
                f'[state]\nfile = "{os.path.join(tmp, name + "-state.json")}"\n'
                '[daemon]\nlog_target = "stderr"\n')
    args = [QUATD, "--config", config, *extra]
    if os.geteuid() == 0:
        args.append("--allow-root")
    d = Session(tmp, name, args)
    try:
        wait_for(lambda: os.path.exists(sock), 20, "the socket")
        with Client(sock, timeout=10) as u, Client(tcp=("127.0.0.1", port), timeout=10) as t:
            wait_for(lambda: u.status()["samples"] > 0, 20, "samples")
            for fmt in ("quaternion", "matrix", "euler", "raw"):
                u.watch(format=fmt, rate=50)
                u.poll()
            u.stop_watching()
            frames = t.watch(encoding="binary", format="matrix")
            next(frames)
            d.signal(1)  # SIGHUP: reload
            time.sleep(0.3)
            assert u.status()["class"] == "STATUS"
            next(frames)
    finally:
        rc = d.stop()
    assert rc == 0, f"quatd exited {rc}; see {d.log.name}"
    return d.trace


LINE = re.compile(r"^\d+\s+(?:<\.\.\. )?([a-z_0-9]+)(\(| resumed>)")
SOCKET = re.compile(r"^\d+\s+socket(?:pair)?\((AF_[A-Z0-9]+)")
WX = re.compile(r"^\d+\s+(mmap|mprotect|pkey_mprotect)\(.*PROT_WRITE\|PROT_EXEC|"
                r"^\d+\s+(mmap|mprotect|pkey_mprotect)\(.*PROT_EXEC\|PROT_WRITE|"
                r"^\d+\s+(mmap|mprotect|pkey_mprotect)\(.*PROT_READ\|PROT_WRITE\|PROT_EXEC")


def traced(path):
    """(syscall names, address families, lines mapping memory writable and executable)."""
    calls, families, wx = set(), set(), []
    seen_exec = False
    with open(path) as f:
        for line in f:
            m = LINE.match(line)
            if not m:
                continue
            # Everything up to quatd's own execve belongs to strace's child setting it up.
            if not seen_exec:
                seen_exec = m.group(1) == "execve"
                continue
            calls.add(m.group(1))
            s = SOCKET.match(line)
            if s:
                families.add(s.group(1))
            if WX.match(line):
                wx.append(line.strip())
    return calls, families, wx


class UnitSandbox(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.settings = unit_settings(UNIT)
        cls.allowed = allowed_syscalls(cls.settings, syscall_groups())
        cls.families = set(cls.settings["RestrictAddressFamilies"][0].split())

    def check(self, trace):
        calls, families, wx = traced(trace)
        self.assertGreater(len(calls), 20, "the trace is implausibly short")
        self.assertEqual(sorted(calls - self.allowed), [],
                         "system calls the unit's SystemCallFilter= would refuse")
        self.assertEqual(sorted(families - self.families), [],
                         "address families outside RestrictAddressFamilies=")
        if self.settings.get("MemoryDenyWriteExecute") == ["yes"]:
            self.assertEqual(wx, [], "writable and executable mappings")

    def test_the_filter_is_the_one_this_test_reads(self):
        # Sanity of the parser: things the daemon needs are allowed, privileged calls are not.
        for ok in ("epoll_wait", "sendmsg", "accept4", "timerfd_settime", "signalfd4", "ioctl"):
            self.assertIn(ok, self.allowed)
        for refused in ("setrlimit", "sched_setscheduler", "reboot", "mount"):
            self.assertNotIn(refused, self.allowed)

    def test_replay_session_stays_inside_the_sandbox(self):
        with tempfile.TemporaryDirectory() as tmp:
            self.check(exercise(tmp, "replay", f"replay:{LOG}?speed=2&loop=1"))

    def test_serial_session_stays_inside_the_sandbox(self):
        with tempfile.TemporaryDirectory() as tmp:
            pty = subprocess.Popen([QUATCTL, "serve-pty", LOG, "--protocol", "imuf", "--loop"],
                                   stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            try:
                path = pty.stdout.readline().strip()
                self.assertTrue(path.startswith("/dev/"), path)
                self.check(exercise(tmp, "serial", f"serial:{path}?protocol=imuf"))
            finally:
                pty.terminate()
                pty.wait(10)
                pty.stdout.close()


if __name__ == "__main__":
    unittest.main()
