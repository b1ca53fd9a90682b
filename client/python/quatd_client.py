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

        ring = c.watch_shm(format="quaternion")    # docs/protocol.md "Shared memory"
        while not ring.ended:
            frame = ring.wait_next(1.0)            # a Frame, or None after 1 s without one
            if frame is not None:
                print(frame.seq, frame.values, ring.missed)

Records are the JSON objects of docs/protocol.md, as dicts; binary frames (docs/protocol.md
"Binary frames") are decoded into Frame named tuples. A server ERROR record raises QuatdError.
Only the standard library is used.
"""

import collections
import ctypes
import fcntl
import json
import math
import mmap
import os
import platform
import socket
import struct
import time

__all__ = ["Client", "QuatdError", "Frame", "ShmReader", "decode_frame", "frame_size",
           "frame_size_of", "FLAG_NAMES", "FORMATS", "EXTRAS", "DEFAULT_SOCKET", "MAX_LINE"]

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


# -- the shared-memory ring (docs/protocol.md "Shared memory") ------------------------------

RING_MAGIC = b"QATDRING"
RING_VERSION = 1
RING_HEADER = struct.Struct("=8sIIIII")  # magic, version, header size, slot size, slots, frame
RING_WRITE_SEQ = 64   # uint64: records written so far
RING_STATE = 72       # uint32: 0 live, 1 ended
RING_WAKE = 76        # uint32 futex word
U64 = struct.Struct("=Q")
U32 = struct.Struct("=I")
# SYS_futex by machine; elsewhere wait() polls the ring every half millisecond instead.
_SYS_FUTEX = {"x86_64": 202, "aarch64": 98, "riscv64": 98, "armv7l": 240, "i686": 240}
_FUTEX_WAIT = 0


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


class _FutexWaiter:
    """FUTEX_WAIT on the ring's wake word through libc's syscall(). The word is in a second,
    one-page read-only mapping made with libc's mmap (a futex of a shared mapping is known by
    its file and offset, so it is the same futex the daemon wakes); Python's mmap objects of a
    read-only mapping give no address."""

    def __init__(self, fd):
        self._libc = ctypes.CDLL(None, use_errno=True)
        self._libc.mmap.restype = ctypes.c_void_p
        self._libc.mmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int,
                                    ctypes.c_int, ctypes.c_long]
        self._libc.munmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
        self._libc.syscall.restype = ctypes.c_long
        self._nr = _SYS_FUTEX[platform.machine()]
        self._len = mmap.PAGESIZE
        addr = self._libc.mmap(None, self._len, mmap.PROT_READ, mmap.MAP_SHARED, fd, 0)
        if addr in (None, ctypes.c_void_p(-1).value):
            raise OSError(ctypes.get_errno(), "mmap of the ring's header failed")
        self._addr = addr

    def wait(self, seen, timeout):
        ts = _Timespec(int(timeout), int((timeout % 1) * 1e9))
        self._libc.syscall(ctypes.c_long(self._nr), ctypes.c_void_p(self._addr + RING_WAKE),
                           ctypes.c_int(_FUTEX_WAIT), ctypes.c_uint(seen), ctypes.byref(ts),
                           None, ctypes.c_int(0))

    def close(self):
        if self._addr:
            self._libc.munmap(ctypes.c_void_p(self._addr), self._len)
            self._addr = None


class ShmReader:
    """The records of a `"transport":"shm"` watch, read from the ring the daemon passed: binary
    frames (Frame tuples, as decode_frame gives), in order, from the WATCH answer on; records
    that were overwritten before this reader got to them are skipped and counted in `missed`,
    never returned torn. Reading makes no system call; wait() blocks on the ring's futex.

    The slot check is the C++ client's seqlock (client/src/shm_ring.cpp) without its fences:
    Python has none to give. It is sound where loads are not reordered with other loads
    (x86-64); on weaker machines a torn copy is very unlikely but not excluded — use the C++
    client where that matters."""

    def __init__(self, fd, start=None):
        self._fd = fd
        self._mm = None
        self._futex = None
        try:
            if not fcntl.fcntl(fd, fcntl.F_GET_SEALS) & fcntl.F_SEAL_SHRINK:
                raise QuatdError("ring: the descriptor is not a memfd sealed against shrinking")
            size = os.fstat(fd).st_size
            if size < 128:
                raise QuatdError(f"ring: {size} bytes, shorter than its header")
            self._mm = mmap.mmap(fd, size, flags=mmap.MAP_SHARED, prot=mmap.PROT_READ)
            magic, version, header, slot_size, slots, frame = RING_HEADER.unpack_from(self._mm)
            if magic != RING_MAGIC:
                raise QuatdError("ring: bad magic (not a quatd ring)")
            if version != RING_VERSION:
                raise QuatdError(f"ring: version {version} (this client reads version "
                                 f"{RING_VERSION})")
            if (header != 128 or frame < FRAME_HEADER.size or frame % 8 or slots < 2
                    or slots & (slots - 1) or slot_size != (8 + frame + 63) // 64 * 64
                    or header + slot_size * slots > size):
                raise QuatdError(f"ring: {slots} slots of {slot_size} bytes for {frame}-byte "
                                 f"frames do not fit its {size} bytes")
            self.slots, self.slot_size, self.frame_size = slots, slot_size, frame
            written = self.written
            self.position = written if start is None else min(start, written)
            self.missed = 0
            try:
                self._futex = _FutexWaiter(fd)
            except (KeyError, OSError, AttributeError):
                self._futex = None  # wait() polls instead
        except BaseException:
            self.close()
            raise

    def close(self):
        if self._futex is not None:
            self._futex.close()
            self._futex = None
        if self._mm is not None:
            self._mm.close()
            self._mm = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def written(self):
        """Records written to the ring so far."""
        return U64.unpack_from(self._mm, RING_WRITE_SEQ)[0]

    @property
    def ended(self):
        """The daemon ended the ring (the watch stopped, its connection closed) and every
        record has been read or missed."""
        return U32.unpack_from(self._mm, RING_STATE)[0] != 0 and self.position >= self.written

    def next_bytes(self):
        """The next record's frame (bytes), or None when no new one has been written."""
        while True:
            k = self.position
            off = 128 + self.slot_size * (k & (self.slots - 1))
            want = 2 * k + 2
            s1 = U64.unpack_from(self._mm, off)[0]
            if s1 < want:
                return None
            if s1 == want:
                data = self._mm[off + 8:off + 8 + self.frame_size]
                s2 = U64.unpack_from(self._mm, off)[0]
                if s2 == s1:
                    self.position = k + 1
                    return data
                s1 = s2
            # Overwritten (or torn): skip as the C++ reader does, counting every record passed.
            newer = (s1 - 1) // 2 if s1 % 2 else s1 // 2 - 1
            to = newer + 1 - self.slots
            w = self.written
            if w >= self.slots and w - self.slots > to:
                to = w - self.slots
            to = max(to, k + 1)
            self.missed += to - k
            self.position = to

    def next(self):
        """The next record as a Frame, or None when no new one has been written."""
        data = self.next_bytes()
        return None if data is None else decode_frame(data)

    def wait(self, timeout):
        """Waits at most `timeout` seconds until a record is there to read; False on timeout
        or once the ring has ended."""
        deadline = time.monotonic() + timeout
        while True:
            seen = U32.unpack_from(self._mm, RING_WAKE)[0]
            if self.written > self.position:
                return True
            if self.ended:
                return False
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            if self._futex is not None:
                self._futex.wait(seen, left)
            else:
                time.sleep(min(left, 0.0005))

    def wait_next(self, timeout):
        """next(), waiting at most `timeout` seconds for a record; None on timeout or once the
        ring has ended."""
        deadline = time.monotonic() + timeout
        while True:
            frame = self.next()
            if frame is not None:
                return frame
            left = deadline - time.monotonic()
            if left <= 0 or not self.wait(left):
                return self.next()

    def __iter__(self):
        """Every record until the ring ends (blocking between them)."""
        while True:
            frame = self.wait_next(1.0)
            if frame is not None:
                yield frame
            elif self.ended:
                return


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
        self._fds = []  # descriptors the daemon passed (a ring), oldest first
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
        for fd in self._fds:
            os.close(fd)
        self._fds = []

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
        if self._sock.family == socket.AF_UNIX:
            # recv_fds, not recv: a descriptor the daemon passes (a ring) comes with its bytes.
            chunk, fds, _, _ = socket.recv_fds(self._sock, 65536, 4)
            self._fds.extend(fds)
            while len(self._fds) > 8:  # nobody asked for these: do not let them pile up
                os.close(self._fds.pop(0))
        else:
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

    def watch_shm(self, format="quaternion", rate=0, frame=None, extras=None, body=None,
                  source=None):
        """Subscribes through a shared-memory ring (docs/protocol.md "Shared memory"; Unix socket
        only) and returns its ShmReader: binary frames, read without system calls. Keep this
        connection open while reading (closing it ends the subscription); the daemon's END line
        and answers to commands still come over it. The WATCH answer, with the ring's shape, is
        kept in `self.watch_settings`."""
        cmd = {"cmd": "watch", "format": format, "encoding": "binary", "transport": "shm"}
        for key, value in (("frame", frame), ("body", body), ("source", source)):
            if value is not None:
                cmd[key] = value
        if extras:
            cmd["extras"] = list(extras)
        if rate:
            cmd["rate"] = rate
        for fd in self._fds:  # only the answer's descriptor is the ring
            os.close(fd)
        self._fds = []
        self.watch_settings = self.request(cmd, "WATCH")
        if not self._fds:
            raise QuatdError("quatd sent no ring with its WATCH answer")
        fd = self._fds.pop(0)
        return ShmReader(fd, self.watch_settings.get("ring", {}).get("start"))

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
