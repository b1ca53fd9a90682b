# SPDX-License-Identifier: MIT
"""quatd_client: a dependency-free Python client for quatd's socket protocol, version 1.

    from quatd_client import Client
    with Client() as c:                       # /run/quatd/quatd.sock, or Client(tcp=("127.0.0.1", 4747))
        print(c.version)                      # {'class': 'VERSION', 'release': ..., 'proto': 1}
        print(c.poll())                       # one ORIENTATION record
        for rec in c.watch(format="euler", rate=10):
            print(rec["t"], rec["euler"], rec["flags"])

        for frame in c.watch(encoding="binary"):   # binary frames, as Frame tuples
            print(frame.seq, frame.t, frame.values, frame.flag_names)

        for rec in c.watch(extras=["rate", "lin_acc"]):   # docs/protocol.md "Extras"
            if "attitude_valid" in rec["flags"]:
                print(rec["rate"], rec["lin_acc"])

Records are the JSON objects of docs/protocol.md, as dicts; binary frames (docs/protocol.md
"Binary frames") are decoded into Frame named tuples. A server ERROR record raises QuatdError.
Only the standard library is used.
"""

import collections
import json
import math
import socket
import struct

__all__ = ["Client", "QuatdError", "Frame", "decode_frame", "frame_size", "frame_size_of",
           "FLAG_NAMES", "FORMATS", "EXTRAS", "DEFAULT_SOCKET", "MAX_LINE"]

DEFAULT_SOCKET = "/run/quatd/quatd.sock"
MAX_LINE = 4096  # the server closes a connection that sends a longer line


class QuatdError(Exception):
    """The server answered with an ERROR record, or the connection broke."""


# -- binary frames (docs/protocol.md "Binary frames") -----------------------------------------

FRAME_MAGIC = b"QATD"
FRAME_VERSION = 1
FRAME_HEADER = struct.Struct("<4sBBHQq")  # magic, version, format, flags, seq, t_ns: 24 bytes
#: format byte -> (name, number of float64 values)
FORMATS = {1: ("quaternion", 4), 2: ("matrix", 9), 3: ("euler", 3), 4: ("raw", 9)}
#: flag names in bit order (bit 0 first), the same as the JSON "flags" array
FLAG_NAMES = ("initializing", "rest", "accel_rejected", "mag_rejected", "no_mag", "stale",
              "rejected", "attitude_valid", "heading_valid", "mag_disturbed", "mode_6d",
              "heading_initializing", "saturated", "after_gap", "time_estimated",
              "extrapolated")
#: extras in bit order (bit 0 first): (name, number of float64 values); docs/protocol.md "Extras"
EXTRAS = (("rate", 3), ("lin_acc", 3), ("lin_acc_earth", 3), ("utc", 1), ("latency", 1),
          ("cov", 9))
FRAME_HAS_EXTRAS = 0x80  # format byte bit: the payload is followed by extras
EXTRAS_HEADER = struct.Struct("<II")  # extras mask, number of float64 values that follow


class Frame(collections.namedtuple("Frame", "format seq t_ns flags values extras",
                                   defaults=(None,))):
    """One binary frame: format name, seq, t in ns (int), flag bits (int), values (tuple of
    floats: w x y z / r00..r22 / yaw pitch roll / gx gy gz ax ay az mx my mz; NaN when a
    raw magnetometer value was not measured), extras (dict name -> float or list of floats,
    as in the JSON encoding; None for a frame without extras)."""

    @property
    def t(self):
        """Time in seconds (float)."""
        return self.t_ns * 1e-9

    @property
    def flag_names(self):
        """The names of the set flags, in bit order."""
        return [n for i, n in enumerate(FLAG_NAMES) if self.flags >> i & 1]

    def as_record(self):
        """The frame as the dict the JSON encoding would carry (mag omitted when NaN)."""
        rec = {"seq": self.seq, "t": self.t, "flags": self.flag_names}
        v = list(self.values)
        if self.format == "raw":
            rec.update({"class": "SAMPLE", "g": v[0:3], "a": v[3:6]})
            if not any(math.isnan(x) for x in v[6:9]):
                rec["m"] = v[6:9]
        else:
            key = {"quaternion": "q", "matrix": "R", "euler": "euler"}[self.format]
            rec.update({"class": "ORIENTATION", key: v})
        rec.update(self.extras or {})
        return rec


def frame_size(format_byte):
    """Whole size in bytes of a frame without extras for a format byte, or None when the format
    is unknown (or has extras: see frame_size_of)."""
    f = FORMATS.get(format_byte)
    return None if f is None else FRAME_HEADER.size + 8 * f[1]


def frame_size_of(head):
    """The size of the frame `head` (bytes, at least the 24-byte header) begins; None for an
    unknown format. For a frame with extras whose count is not in `head` yet, the number of
    bytes needed to read it (call again once that many are there)."""
    f = FORMATS.get(head[5] & ~FRAME_HAS_EXTRAS & 0xFF)
    if f is None:
        return None
    base = FRAME_HEADER.size + 8 * f[1]
    if not head[5] & FRAME_HAS_EXTRAS:
        return base
    if len(head) < base + EXTRAS_HEADER.size:
        return base + EXTRAS_HEADER.size
    _, count = EXTRAS_HEADER.unpack_from(head, base)
    return base + EXTRAS_HEADER.size + 8 * count


def decode_frame(data):
    """Decodes one whole frame (bytes); raises ValueError naming what is wrong."""
    if len(data) < FRAME_HEADER.size:
        raise ValueError(f"frame of {len(data)} bytes is shorter than its 24-byte header")
    magic, version, fmt, flags, seq, t_ns = FRAME_HEADER.unpack_from(data)
    if magic != FRAME_MAGIC:
        raise ValueError(f"bad frame magic {magic!r}")
    if version != FRAME_VERSION:
        raise ValueError(f"unsupported frame version {version}")
    base_fmt = fmt & ~FRAME_HAS_EXTRAS & 0xFF
    if base_fmt not in FORMATS:
        raise ValueError(f"unknown frame format {fmt}")
    name, n = FORMATS[base_fmt]
    size = frame_size_of(data)
    if len(data) != size:
        raise ValueError(f"{name} frame of {len(data)} bytes (expected {size})")
    values = struct.unpack_from(f"<{n}d", data, FRAME_HEADER.size)
    if not fmt & FRAME_HAS_EXTRAS:
        return Frame(name, seq, t_ns, flags, values)
    mask, count = EXTRAS_HEADER.unpack_from(data, FRAME_HEADER.size + 8 * n)
    extra = struct.unpack_from(f"<{count}d", data, FRAME_HEADER.size + 8 * n + EXTRAS_HEADER.size)
    extras, at = {}, 0
    for bit, (key, width) in enumerate(EXTRAS):
        if mask >> bit & 1 and at + width <= count:
            extras[key] = extra[at] if width == 1 else list(extra[at:at + width])
            at += width
    return Frame(name, seq, t_ns, flags, values, extras)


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
        self.end_reason = None  # the reason of the daemon's END record, once the stream ended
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

    def _fill(self):
        chunk = self._sock.recv(65536)
        if not chunk:
            raise QuatdError("connection closed by quatd")
        self._buf += chunk

    def _read_unit(self):
        """The next JSON line (bytes) or Frame: a unit starting with 'Q' is a frame whose
        size follows from its format byte, anything else is a line up to its newline."""
        while True:
            if self._buf[:1] == FRAME_MAGIC[:1]:
                if len(self._buf) >= FRAME_HEADER.size:
                    size = frame_size_of(self._buf)
                    if size is None:
                        raise QuatdError(f"unknown frame format {self._buf[5]} from quatd")
                    if len(self._buf) >= size and frame_size_of(self._buf) == size:
                        data, self._buf = self._buf[:size], self._buf[size:]
                        return decode_frame(data)
            elif b"\n" in self._buf:
                line, self._buf = self._buf.split(b"\n", 1)
                return line
            self._fill()

    def _read_record(self):
        while True:
            unit = self._read_unit()
            if isinstance(unit, Frame):
                return unit
            record = json.loads(unit)
            if record.get("class") == "ERROR":
                raise QuatdError(record.get("message", "error"))
            return record

    def read(self):
        """The next record the server sends (streamed records first, in order): a dict for a
        JSON line, a Frame for a binary frame."""
        if self._pending:
            return self._pending.pop(0)
        return self._read_record()

    def request(self, command, answer_class):
        """Sends a command and returns the first record of `answer_class`; records of other
        classes that arrive meanwhile (a running watch) are kept for read()."""
        self.send(command)
        while True:
            record = self._read_record()
            if isinstance(record, dict) and record.get("class") == answer_class:
                return record
            self._pending.append(record)

    # -- commands ---------------------------------------------------------------------------

    def poll(self):
        """One record of the latest sample, now, in the format of the last watch (an
        ORIENTATION record, or SAMPLE after a raw watch), marked "poll": true; also during a
        watch, whose records are kept for the stream."""
        return self._marked_answer({"cmd": "poll"}, "poll")

    def get(self, at, clock="t"):
        """The ORIENTATION record at instant `at` (seconds on the records' "t" clock, or UTC
        seconds since 1970 with clock="utc"), interpolated from the daemon's last 2 s or
        propagated a short way past the newest sample (flag "extrapolated"); marked "get":
        true. An instant outside the history raises QuatdError with the daemon's message."""
        cmd = {"cmd": "get", "at": at}
        if clock != "t":
            cmd["clock"] = clock
        return self._marked_answer(cmd, "get")

    def _marked_answer(self, cmd, mark):
        self.send(cmd)
        while True:
            record = self._read_record()
            if isinstance(record, dict) and record.get(mark) is True:
                return record
            if isinstance(record, dict) and record.get("class") == "ERROR":
                raise QuatdError(record.get("message", f"{mark} failed"))
            self._pending.append(record)

    def status(self):
        """The STATUS record: source, rates, counters, clients, bias, filter state."""
        return self.request({"cmd": "status"}, "STATUS")

    def watch(self, format="quaternion", rate=0, frame=None, count=None, encoding="json",
              extras=None, body=None, source=None):
        """Subscribes now and returns an iterator over the records (dicts for encoding "json",
        Frame tuples for "binary"); `count` stops after that many. `frame` None takes the
        daemon's output.frame, `body` ("FLU" or "FRD") None its output.body. `extras` names values every record carries besides (EXTRAS:
        "rate", "lin_acc", "lin_acc_earth", "utc", "latency"). The WATCH answer is kept in
        `self.watch_settings`; refused settings raise QuatdError here, not on the first
        record. `source` names one of the daemon's IMUs (None: its first); JSON records then
        carry "source" when the daemon has several."""
        cmd = {"cmd": "watch", "format": format, "encoding": encoding}
        if frame is not None:
            cmd["frame"] = frame
        if body is not None:
            cmd["body"] = body
        if source is not None:
            cmd["source"] = source
        if extras:
            cmd["extras"] = list(extras)
        if rate:
            cmd["rate"] = rate
        self.watch_settings = self.request(cmd, "WATCH")
        return self._records(count)

    def _records(self, count):
        """Ends at the daemon's END record (its replay ended, it was stopped); a connection
        that closes without one raises QuatdError."""
        n = 0
        while count is None or n < count:
            record = self.read()
            if isinstance(record, dict) and record.get("class") == "END":
                self.end_reason = record.get("reason", "")
                return
            yield record
            n += 1

    def stop_watching(self):
        """Stops the stream; returns the WATCH answer. Records already on their way are kept
        for read()."""
        answer = self.request({"cmd": "watch", "enable": False}, "WATCH")
        return answer

    # Control commands answer {"class":"ACK","cmd":...}; they are refused (QuatdError) unless
    # [control] enabled = true and this peer's uid/gid is allowed, and never work over TCP.

    def reset(self):
        """Starts over: forgets the orientation, the tare and the set heading (not the gyro
        bias, the magnetic reference or the calibration) and re-initialises."""
        return self.request({"cmd": "reset"}, "ACK")

    def set_heading(self, deg, frame=None):
        """Makes the yaw `deg` degrees, in [-360, 360], in `frame`'s sense of yaw (ENU, NED or
        NWU; default: the daemon's output.frame). An offset that stays, also in 9D."""
        cmd = {"cmd": "set_heading", "deg": deg}
        if frame is not None:
            cmd["frame"] = frame
        return self.request(cmd, "ACK")

    def tare(self):
        """Makes the current orientation the identity."""
        return self.request({"cmd": "tare"}, "ACK")
