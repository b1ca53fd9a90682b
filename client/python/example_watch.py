#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Prints the orientation of a running quatd as yaw, pitch and roll in degrees.

    python3 example_watch.py [--socket PATH | --tcp HOST:PORT] [--count N] [--rate HZ] [--binary]
"""

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from quatd_client import DEFAULT_SOCKET, Client, Frame, QuatdError  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--socket", default=DEFAULT_SOCKET, help="quatd's Unix socket")
    p.add_argument("--tcp", help="HOST:PORT instead of the Unix socket")
    p.add_argument("--count", type=int, help="stop after N records")
    p.add_argument("--rate", type=float, default=10, help="records per second (default 10)")
    p.add_argument("--binary", action="store_true", help="take the stream as binary frames")
    a = p.parse_args()
    try:
        if a.tcp:
            host, _, port = a.tcp.rpartition(":")
            client = Client(tcp=(host, int(port)))
        else:
            client = Client(a.socket)
    except OSError as e:
        sys.exit(f"cannot connect to {a.tcp or a.socket}: {e.strerror or e} — is quatd running?")
    with client:
        print(f"{'seq':>8} {'t_s':>10} {'yaw':>8} {'pitch':>8} {'roll':>8}  flags")
        try:
            for rec in client.watch(format="euler", rate=a.rate, count=a.count,
                                    encoding="binary" if a.binary else "json"):
                if isinstance(rec, Frame):
                    seq, t, angles, flags = rec.seq, rec.t, rec.values, rec.flag_names
                else:
                    seq, t, angles, flags = rec["seq"], rec["t"], rec["euler"], rec["flags"]
                yaw, pitch, roll = (math.degrees(x) for x in angles)
                print(f"{seq:>8} {t:>10.3f} {yaw:>8.2f} {pitch:>8.2f} {roll:>8.2f}  "
                      f"{','.join(flags) or '-'}", flush=True)
        except QuatdError as e:
            if a.count is not None:
                sys.exit(f"quatd: {e}")  # the stream ended before --count records
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
