# SPDX-License-Identifier: MIT
"""quatd_client: a dependency-free Python client for quatd's socket protocol, version 1.

    from quatd_client import Client
    with Client() as c:                       # /run/quatd/quatd.sock, or Client(tcp=("127.0.0.1", 4747))
        print(c.version)                      # {'class': 'VERSION', 'release': ..., 'proto': 1}
        print(c.poll())                       # one ORIENTATION record
        for rec in c.watch(format="euler", rate=10):
            print(rec["t"], rec["euler"], rec["flags"])

Records are the JSON objects of docs/protocol.md, as dicts. A server ERROR record raises
QuatdError. Only the standard library is used.
"""

import json
import socket

__all__ = ["Client", "QuatdError", "DEFAULT_SOCKET", "MAX_LINE"]

DEFAULT_SOCKET = "/run/quatd/quatd.sock"
MAX_LINE = 4096  # the server closes a connection that sends a longer line


class QuatdError(Exception):
    """The server answered with an ERROR record, or the connection broke."""


class Client:
    """One connection to quatd (Unix socket by default, TCP when `tcp=(host, port)`)."""

    def __init__(self, path=DEFAULT_SOCKET, tcp=None, timeout=5.0):
        if tcp is not None:
            self._sock = socket.create_connection(tcp, timeout=timeout)
        else:
            self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            self._sock.settimeout(timeout)
            self._sock.connect(path)
        self._buf = b""
        self._pending = []  # records read while waiting for a command's answer
        self.version = self._read_record()
        if self.version.get("class") != "VERSION":
            raise QuatdError(f"expected a VERSION greeting, got {self.version!r}")
        if self.version.get("proto") != 1:
            raise QuatdError(f"unsupported protocol version {self.version.get('proto')!r}")

    # -- plumbing -------------------------------------------------------------------------

    def close(self):
        self._sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send(self, command):
        """Sends one command object (a dict) as a JSON line."""
        line = json.dumps(command, separators=(",", ":")).encode() + b"\n"
        if len(line) > MAX_LINE:
            raise ValueError(f"command longer than {MAX_LINE} bytes")
        self._sock.sendall(line)

    def _read_line(self):
        while b"\n" not in self._buf:
            chunk = self._sock.recv(65536)
            if not chunk:
                raise QuatdError("connection closed by quatd")
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        return line

    def _read_record(self):
        record = json.loads(self._read_line())
        if record.get("class") == "ERROR":
            raise QuatdError(record.get("message", "error"))
        return record

    def read(self):
        """The next record the server sends (streamed records first, in order)."""
        if self._pending:
            return self._pending.pop(0)
        return self._read_record()

    def request(self, command, answer_class):
        """Sends a command and returns the first record of `answer_class`; records of other
        classes that arrive meanwhile (a running watch) are kept for read()."""
        self.send(command)
        while True:
            record = self._read_record()
            if record.get("class") == answer_class:
                return record
            self._pending.append(record)

    # -- commands ---------------------------------------------------------------------------

    def poll(self):
        """One ORIENTATION record, now."""
        return self.request({"cmd": "poll"}, "ORIENTATION")

    def status(self):
        """The STATUS record: source, rates, counters, clients, bias, filter state."""
        return self.request({"cmd": "status"}, "STATUS")

    def watch(self, format="quaternion", rate=0, frame="ENU", count=None):
        """Subscribes (JSON encoding) and yields records; `count` stops after that many.
        The WATCH answer is kept in `self.watch_settings`."""
        cmd = {"cmd": "watch", "format": format, "encoding": "json", "frame": frame}
        if rate:
            cmd["rate"] = rate
        self.watch_settings = self.request(cmd, "WATCH")
        n = 0
        while count is None or n < count:
            yield self.read()
            n += 1

    def stop_watching(self):
        self.send({"cmd": "watch", "enable": False})

    def reset(self):
        return self.request({"cmd": "reset"}, "OK")

    def set_heading(self, deg):
        return self.request({"cmd": "set_heading", "deg": deg}, "OK")

    def tare(self):
        return self.request({"cmd": "tare"}, "OK")
