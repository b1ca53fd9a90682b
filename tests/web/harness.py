# SPDX-License-Identifier: MIT
"""quatd on a replay of the bundled log, quatd-web in front of it, headless Chromium driven over
the DevTools protocol, and a watcher that keeps what quatd published. Environment: QUATD_PATH,
QUATD_WEB_PATH, QUATD_SOURCE_DIR, QUATD_CHROMIUM (test_page only). Every wait is bounded; every
process started here is stopped here."""

import asyncio
import collections
import json
import os
import select
import shutil
import socket
import subprocess
import tempfile
import threading
import time
import urllib.request

import websockets

SOURCE_DIR = os.environ["QUATD_SOURCE_DIR"]
QUATD = os.environ["QUATD_PATH"]
QUATD_WEB = os.environ["QUATD_WEB_PATH"]
LOG = os.path.join(SOURCE_DIR, "data", "broad_21_fast_combined_30-60s.csv")
WWW = os.path.join(SOURCE_DIR, "web", "www")


def wait_for(predicate, timeout, what):
    until = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > until:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.02)


def stop_process(proc, timeout=10):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Daemon:
    """quatd replaying the excerpt in a loop at its own pace, on a socket in `directory`."""

    def __init__(self, directory, extra=()):
        self.socket = os.path.join(directory, "q.sock")
        args = [QUATD, "--source", f"replay:{LOG}?speed=1&loop=1", "--socket", self.socket,
                "--log-target", "stderr", *extra]
        if os.geteuid() == 0:
            args.append("--allow-root")
        self.log = open(os.path.join(directory, "quatd.log"), "w")
        self.proc = subprocess.Popen(args, stdout=self.log, stderr=subprocess.STDOUT)
        try:
            wait_for(self._accepts, 10, "quatd's socket")
        except BaseException:
            self.stop()
            raise

    def _accepts(self):
        if self.proc.poll() is not None:
            raise AssertionError(f"quatd exited with {self.proc.returncode}")
        probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            probe.connect(self.socket)
            return True
        except OSError:
            return False
        finally:
            probe.close()

    def stop(self):
        stop_process(self.proc)
        if not self.log.closed:
            self.log.close()


class Web:
    """quatd-web for `daemon` on a free loopback port; its stderr goes to web.log."""

    def __init__(self, directory, daemon_socket, extra=()):
        self.port = free_port()
        self.log_path = os.path.join(directory, "web.log")
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [QUATD_WEB, "--socket", daemon_socket, "--listen", f"127.0.0.1:{self.port}",
             "--www", WWW, *extra],
            stdout=subprocess.PIPE, stderr=self.log, text=True)
        ready, _, _ = select.select([self.proc.stdout], [], [], 10)
        self.first_line = self.proc.stdout.readline() if ready else ""
        if not self.first_line.startswith("quatd-web: http://"):
            self.stop()
            raise AssertionError(f"quatd-web did not start: {self.first_line!r}, {self.log_text()}")
        self.url = self.first_line.split(" ", 1)[1].strip()
        self.base = f"http://127.0.0.1:{self.port}"
        self.ws = f"ws://127.0.0.1:{self.port}/"

    def log_text(self):
        if not self.log.closed:
            self.log.flush()
        with open(self.log_path) as f:
            return f.read()

    def rss_kib(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        raise AssertionError("no VmRSS")

    def alive(self):
        return self.proc.poll() is None

    def stop(self):
        stop_process(self.proc)
        if not self.proc.stdout.closed:
            self.proc.stdout.close()
        self.log.close()
        return self.proc.returncode


class Watcher:
    """A watch of its own on quatd (every record, frame `frame`): the quaternions quatd
    published lately, to find what the page shows among them."""

    def __init__(self, daemon_socket, frame="ENU"):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.connect(daemon_socket)
        self.sock.settimeout(0.5)
        self.sock.sendall(json.dumps({"cmd": "watch", "rate": 0, "frame": frame}).encode() + b"\n")
        self.history = collections.deque(maxlen=20000)
        self.lock = threading.Lock()
        self.stopping = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        buf = b""
        while not self.stopping:
            try:
                chunk = self.sock.recv(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            if not chunk:
                return
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for line in lines:
                rec = json.loads(line)
                if rec.get("class") == "ORIENTATION":
                    with self.lock:
                        self.history.append(rec["q"])

    def closest(self, q):
        """The smallest max-abs difference between `q` and a published quaternion, up to sign
        (q and -q are one rotation: quatd's NED and NWU records do not all have w >= 0, the
        page's do)."""
        with self.lock:
            return min((min(max(abs(a - b) for a, b in zip(p, q)),
                            max(abs(a + b) for a, b in zip(p, q))) for p in self.history),
                       default=float("inf"))

    def stop(self):
        self.stopping = True
        self.thread.join(5)
        self.sock.close()


def chromium_args(user_dir, port):
    """Headless Chromium that talks to nobody but this machine (docs/web.md, tests)."""
    return [os.environ["QUATD_CHROMIUM"], "--headless", "--no-sandbox",
            "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
            "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--disable-default-apps",
            "--no-proxy-server",
            # Every host name unresolvable; the rules apply to IP literals too, hence 127.0.0.1.
            "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1",
            "--disable-features=MediaRouter,OptimizationHints,Translate",
            f"--user-data-dir={user_dir}", f"--remote-debugging-port={port}",
            # For bench/web-load.sh: QUATD_CHROMIUM_WINDOW, the page's size in pixels (w,h), and
            # QUATD_CHROMIUM_FLAGS, more flags (e.g. --disable-gpu-compositing).
            f"--window-size={os.environ.get('QUATD_CHROMIUM_WINDOW', '1280,800')}",
            *os.environ.get("QUATD_CHROMIUM_FLAGS", "").split()]


class Browser:
    """One headless Chromium with one page, driven over the DevTools protocol."""

    def __init__(self, directory, url):
        self.user_dir = tempfile.mkdtemp(dir=directory)
        self.port = free_port()
        self.log = open(os.path.join(directory, "chromium.log"), "w")
        self.proc = subprocess.Popen(chromium_args(self.user_dir, self.port) + [url],
                                     stdout=self.log, stderr=subprocess.STDOUT)
        self.loop = asyncio.new_event_loop()
        self.page_ws = wait_for(self._page_target, 20, "Chromium's DevTools page target")
        async def connect():
            return await websockets.connect(self.page_ws, max_size=None)
        self.conn = self.loop.run_until_complete(connect())
        self.next_id = 0

    def _page_target(self):
        if self.proc.poll() is not None:
            raise AssertionError(f"chromium exited with {self.proc.returncode}")
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/json/list", timeout=2) as r:
                targets = json.load(r)
        except OSError:
            return None
        pages = [t for t in targets if t.get("type") == "page"]
        return pages[0]["webSocketDebuggerUrl"] if pages else None

    def call(self, method, **params):
        async def go():
            self.next_id += 1
            await self.conn.send(json.dumps({"id": self.next_id, "method": method,
                                             "params": params}))
            while True:
                msg = json.loads(await asyncio.wait_for(self.conn.recv(), 20))
                if msg.get("id") == self.next_id:
                    if "error" in msg:
                        raise AssertionError(f"{method}: {msg['error']}")
                    return msg["result"]
        return self.loop.run_until_complete(go())

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return result["result"].get("value")

    def orientation(self):
        """(data-count, data-q as 4 floats or None) of #orientation."""
        v = self.evaluate("(() => { const e = document.getElementById('orientation');"
                          " return e ? [e.dataset.count, e.dataset.q] : null; })()")
        if not v:
            return 0, None
        count, q = v
        return int(count or 0), ([float(x) for x in q.split(",")] if q else None)

    def stop(self):
        try:
            if self.conn is not None:
                self.loop.run_until_complete(self.conn.close())
        except Exception:  # noqa: BLE001 - the browser may already be gone
            pass
        self.loop.close()
        stop_process(self.proc)
        self.log.close()
        shutil.rmtree(self.user_dir, ignore_errors=True)


async def read_until(ws, predicate, timeout):
    """The first message for which predicate(message) holds, within `timeout` seconds."""
    async def go():
        while True:
            m = await ws.recv()
            if predicate(m):
                return m
    return await asyncio.wait_for(go(), timeout)


def run(coro):
    """Runs `coro` on an event loop of its own, closed afterwards."""
    loop = asyncio.new_event_loop()
    try:
        return loop.run_until_complete(coro)
    finally:
        loop.close()


def start_for_class(cls, web_args=()):
    """cls.dir, cls.daemon (quatd on the replay) and cls.web (quatd-web with `web_args`) for a
    test class; each cleanup is registered as its piece starts, so that a failure halfway
    stops the rest."""
    cls.dir = tempfile.TemporaryDirectory()
    cls.addClassCleanup(cls.dir.cleanup)
    cls.daemon = Daemon(cls.dir.name)
    cls.addClassCleanup(cls.daemon.stop)
    cls.web = Web(cls.dir.name, cls.daemon.socket, web_args)
    cls.addClassCleanup(cls.web.stop)
