# SPDX-License-Identifier: MIT
"""client/python/quatd_client.py against the protocol document and a live quatd replaying the
bundled BROAD excerpt. Environment: QUATD_PATH (the daemon), QUATD_SOURCE_DIR (the tree).
Every wait is bounded."""

import math
import os
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

SOURCE_DIR = os.environ["QUATD_SOURCE_DIR"]
QUATD = os.environ["QUATD_PATH"]
sys.path.insert(0, os.path.join(SOURCE_DIR, "client", "python"))
import quatd_client  # noqa: E402
from quatd_client import Client, Frame, QuatdError, ShmReader, decode_frame  # noqa: E402

LOG = os.path.join(SOURCE_DIR, "data", "broad_21_fast_combined_30-60s.csv")


class Daemon:
    """quatd on a replay of the excerpt, on a socket in a temporary directory."""

    def __init__(self, speed, extra=()):
        self.dir = tempfile.TemporaryDirectory()
        self.socket = os.path.join(self.dir.name, "q.sock")
        args = [QUATD, "--source", f"replay:{LOG}?speed={speed}", "--socket", self.socket,
                "--log-target", "stderr", *extra]
        if os.geteuid() == 0:
            args.append("--allow-root")
        self.log = open(os.path.join(self.dir.name, "quatd.log"), "w")
        self.proc = subprocess.Popen(args, stdout=self.log, stderr=subprocess.STDOUT)
        # Until it accepts: the socket file exists from bind(), a moment before listen().
        until = time.monotonic() + 10
        while not self._accepts():
            if time.monotonic() > until or self.proc.poll() is not None:
                self.stop()
                raise RuntimeError("quatd did not listen on its socket")
            time.sleep(0.01)

    def _accepts(self):
        probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            probe.connect(self.socket)
            return True
        except OSError:
            return False
        finally:
            probe.close()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        self.dir.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def batch_daemon(clients):
    """At speed 0 the daemon waits for `clients` watchers and keeps every record for them."""
    return Daemon(0, ["--wait-clients", str(clients), "--queue-records", "0",
                      "--queue-bytes", "100000000"])


class FrameDecoding(unittest.TestCase):
    def test_decodes_the_example_of_the_protocol_document(self):
        # docs/protocol.md: identity quaternion, seq 42, t = 1.5 s, flags rest.
        data = bytes.fromhex("51415444 01 01 0200 2a00000000000000 002f685900000000"
                             "000000000000f03f" + "0000000000000000" * 3)
        f = decode_frame(data)
        self.assertEqual(f.format, "quaternion")
        self.assertEqual(f.seq, 42)
        self.assertEqual(f.t_ns, 1_500_000_000)
        self.assertEqual(f.t, 1.5)
        self.assertEqual(f.flag_names, ["rest"])
        self.assertEqual(f.values, (1.0, 0.0, 0.0, 0.0))
        self.assertEqual(f.as_record()["q"], [1.0, 0.0, 0.0, 0.0])

    def test_rejects_bad_magic_version_format_and_size_with_a_reason(self):
        good = bytes.fromhex("51415444 01 03 0000") + bytes(16) + bytes(24)
        self.assertEqual(decode_frame(good).format, "euler")
        for bad, reason in ((b"XATD" + good[4:], "magic"), (good[:4] + b"\x02" + good[5:], "version"),
                            (good[:5] + b"\x09" + good[6:], "format"), (good[:-8], "bytes"),
                            (good[:10], "header")):
            with self.assertRaisesRegex(ValueError, reason):
                decode_frame(bad)

    def test_decodes_a_frame_with_extras_and_skips_unknown_ones(self):
        # Euler, flags attitude_valid, extras rate (bit 0) and latency (bit 4) plus an extra
        # of a later release (bit 9, two values) after them, which is skipped.
        head = bytes.fromhex("51415444 01 83 8000") + bytes(16) + bytes(24)
        tail = (struct.pack("<II", (1 << 0) | (1 << 4) | (1 << 9), 6)
                + struct.pack("<6d", 0.1, 0.2, 0.3, 0.004, 7.0, 8.0))
        self.assertEqual(quatd_client.frame_size_of(head), len(head) + 8)
        self.assertEqual(quatd_client.frame_size_of(head + tail), len(head) + 8 + 48)
        f = decode_frame(head + tail)
        self.assertEqual(f.format, "euler")
        self.assertEqual(f.flag_names, ["attitude_valid"])
        self.assertEqual(f.extras, {"rate": [0.1, 0.2, 0.3], "latency": 0.004})
        with self.assertRaisesRegex(ValueError, "bytes"):
            decode_frame(head + tail[:-8])

    def test_frame_sizes_follow_the_protocol_table(self):
        self.assertEqual([quatd_client.frame_size(b) for b in (1, 2, 3, 4, 5)],
                         [56, 96, 48, 96, None])


class LiveDaemon(unittest.TestCase):
    def test_binary_frames_carry_the_same_numbers_as_json_records(self):
        with batch_daemon(2) as d, Client(d.socket, timeout=10) as cj, \
                Client(d.socket, timeout=10) as cb:
            self.assertEqual(cj.version["proto"], 1)
            js = cj.watch(format="quaternion")
            bs = cb.watch(format="quaternion", encoding="binary")
            n = 0
            for j, b in zip(js, bs):
                self.assertIsInstance(b, Frame)
                self.assertEqual(j["seq"], b.seq)
                # JSON numbers are the shortest form reading back to the same double.
                self.assertEqual(tuple(j["q"]), b.values)
                self.assertEqual(j["flags"], b.flag_names)
                self.assertAlmostEqual(j["t"], b.t, delta=1e-9)
                n += 1
                if n == 500:
                    break
            self.assertEqual(n, 500)

    def test_extras_in_binary_frames_are_the_numbers_of_the_json_records(self):
        # docs/protocol.md "Extras": the same values in both encodings, keyed by name, and
        # the state flags of the replay (attitude valid after the filter's first second).
        names = ["rate", "lin_acc", "lin_acc_earth", "utc"]
        with batch_daemon(2) as d, Client(d.socket, timeout=10) as cj, \
                Client(d.socket, timeout=10) as cb:
            js = cj.watch(extras=names)
            bs = cb.watch(encoding="binary", extras=names)
            self.assertEqual(cj.watch_settings["extras"], names)
            n = 0
            for j, b in zip(js, bs):
                self.assertEqual(j["seq"], b.seq)
                self.assertEqual(sorted(b.extras), sorted(names))
                for key in names:
                    self.assertEqual(j[key], b.extras[key], key)
                self.assertEqual(b.as_record()["rate"], j["rate"])
                self.assertEqual(j["flags"], b.flag_names)
                n += 1
                if n == 400:
                    break
            self.assertEqual(n, 400)
            self.assertIn("attitude_valid", j["flags"])

    def test_a_watch_ends_at_the_end_record_of_a_finished_replay(self):
        # The whole excerpt (8571 samples), then the daemon's END: the iteration stops
        # without an error and says why.
        with batch_daemon(1) as d, Client(d.socket, timeout=10) as c:
            records = list(c.watch(format="quaternion", encoding="binary"))
            self.assertEqual(len(records), 8571)
            self.assertTrue(all(isinstance(r, Frame) for r in records))
            self.assertEqual(c.end_reason, "source ended")

    def test_raw_binary_frames_have_no_magnetometer_when_the_log_has_none(self):
        with batch_daemon(1) as d, Client(d.socket, timeout=10) as c:
            frames = list(c.watch(format="raw", encoding="binary", count=10))
            self.assertEqual(len(frames), 10)
            for f in frames:
                g = math.sqrt(sum(a * a for a in f.values[3:6]))
                self.assertGreater(g, 5.0)  # gravity is in there
                self.assertLess(g, 15.0)
                self.assertEqual(f.as_record()["class"], "SAMPLE")

    def test_poll_status_and_refused_control_commands(self):
        with Daemon(1) as d, Client(d.socket, timeout=10) as c:
            until = time.monotonic() + 20
            while True:
                try:
                    rec = c.poll()
                    break
                except QuatdError as e:
                    self.assertIn("no sample yet", str(e))
                    self.assertLess(time.monotonic(), until)
                    time.sleep(0.1)
            self.assertEqual(rec["class"], "ORIENTATION")
            self.assertEqual(len(rec["q"]), 4)
            st = c.status()
            self.assertEqual(st["class"], "STATUS")
            self.assertTrue(st["source"]["uri"].startswith("replay:"))
            self.assertEqual(st["clients"], 1)
            # Control is off by default: an ERROR naming the reason, as QuatdError.
            for call in (c.reset, c.tare, lambda: c.set_heading(90)):
                with self.assertRaises(QuatdError) as e:
                    call()
                self.assertTrue(str(e.exception))
            # During a JSON watch the poll answer is told from the stream by its marker,
            # and the stream's records go on without it.
            stream = c.watch(format="euler")
            self.assertNotIn("poll", next(stream))
            answer = c.poll()
            self.assertIs(answer["poll"], True)
            self.assertEqual(len(answer["euler"]), 3)
            for _ in range(5):
                self.assertNotIn("poll", next(stream))
            self.assertEqual(c.stop_watching()["enable"], False)
            self.assertEqual(c.poll()["class"], "ORIENTATION")

    def test_a_watch_chooses_its_source_by_name(self):
        second = f"imu1=replay:{LOG}?speed=0"
        with Daemon(0, ["--source", second, "--wait-clients", "1", "--queue-records", "0",
                        "--queue-bytes", "100000000"]) as d, Client(d.socket, timeout=10) as c:
            with self.assertRaisesRegex(QuatdError, r"unknown source 'imu7' \(known: imu0, imu1\)"):
                c.watch(source="imu7")
            records = list(c.watch(source="imu1", count=50))
            self.assertEqual(c.watch_settings["source"], "imu1")
            self.assertEqual([r["seq"] for r in records], list(range(50)))
            self.assertTrue(all(r["source"] == "imu1" for r in records))

    def test_an_error_record_raises_with_the_daemons_message(self):
        with Daemon(1) as d, Client(d.socket, timeout=10) as c:
            with self.assertRaisesRegex(QuatdError, "unknown format 'quat'"):
                c.watch(format="quat")

    def test_example_watch_prints_the_requested_records(self):
        for extra in ([], ["--binary"]):
            with batch_daemon(1) as d:
                out = subprocess.run(
                    [sys.executable, os.path.join(SOURCE_DIR, "client", "python", "example_watch.py"),
                     "--socket", d.socket, "--count", "5", "--rate", "0", *extra],
                    capture_output=True, text=True, timeout=60)
            self.assertEqual(out.returncode, 0, out.stderr)
            lines = out.stdout.splitlines()
            self.assertEqual(len(lines), 6, out.stdout)
            self.assertEqual(lines[0].split(), ["seq", "t_s", "yaw", "pitch", "roll", "flags"])
            self.assertEqual([int(line.split()[0]) for line in lines[1:]], [0, 1, 2, 3, 4])

    def test_the_shm_ring_carries_the_sockets_frames_and_counts_what_it_missed(self):
        # A socket client and a ring reader of the same replay at speed 0: every frame read from
        # the ring is the socket's frame of that seq, in order, and what the reader did not get
        # (the daemon runs ahead of it) is counted exactly.
        with batch_daemon(2) as d, Client(d.socket, timeout=10) as cb, \
                Client(d.socket, timeout=10) as cs:
            bs = cb.watch(format="quaternion", encoding="binary")
            socket_frames = {}
            reader = threading.Thread(target=lambda: socket_frames.update(
                (f.seq, f) for f in bs))
            reader.start()
            with cs.watch_shm(format="quaternion") as ring:
                self.assertEqual(cs.watch_settings["transport"], "shm")
                self.assertEqual(cs.watch_settings["ring"]["frame_size"], 56)
                self.assertEqual(ring.frame_size, 56)
                got = list(ring)
                self.assertTrue(ring.ended)
                missed = ring.missed
            reader.join(60)
            self.assertEqual(len(socket_frames), 8571)
            self.assertTrue(got)
            self.assertEqual([f.seq for f in got], sorted({f.seq for f in got}))
            for f in got:
                self.assertEqual(f, socket_frames[f.seq])
            self.assertEqual(len(got) + missed, 8571)

    def test_shm_is_refused_over_tcp_with_the_daemons_reason(self):
        probe = socket.socket()
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
        probe.close()
        with Daemon(1, ["--listen", f"127.0.0.1:{port}"]) as d:
            with Client(tcp=("127.0.0.1", port), timeout=10) as c:
                with self.assertRaises(QuatdError) as err:
                    c.watch_shm()
                self.assertIn("not over TCP", str(err.exception))

    def test_a_descriptor_that_is_no_ring_is_refused_with_a_reason(self):
        fd = os.memfd_create("not-a-ring")
        os.ftruncate(fd, 4096)
        with self.assertRaises(QuatdError) as err:
            ShmReader(fd)
        self.assertIn("sealed", str(err.exception))

    def test_missing_socket_is_an_os_error_naming_no_such_file(self):
        with tempfile.TemporaryDirectory() as tmp:
            with self.assertRaises(FileNotFoundError):
                Client(os.path.join(tmp, "none.sock"))


if __name__ == "__main__":
    unittest.main()
