# SPDX-License-Identifier: MIT
"""quatd-web under load (bench/web-load.sh): quatd on a 1 kHz simulated IMU, quatd-web at its
default 60 Hz, N page WebSocket clients plus one headless Chromium showing the page. Reports
the update rate each client receives, the rate the browser draws (data-count) and the CPU of
quatd-web and quatd over the measuring window. Not a test: figures, no thresholds."""

import asyncio
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.environ["QUATD_SOURCE_DIR"], "tests", "web"))
import harness  # noqa: E402
import websockets  # noqa: E402

CLIENTS = int(os.environ.get("WEB_BENCH_CLIENTS", "10"))
SECONDS = float(os.environ.get("WEB_BENCH_SECONDS", "10"))
INPUT_HZ = int(os.environ.get("WEB_BENCH_INPUT_HZ", "1000"))


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class SimDaemon(harness.Daemon):
    def __init__(self, directory):  # noqa: D107 - quatd on the simulator instead of the replay
        self.socket = os.path.join(directory, "q.sock")
        args = [harness.QUATD, "--source", f"sim:?motion=sine&rate={INPUT_HZ}&duration=100000",
                "--socket", self.socket, "--log-target", "stderr"]
        if os.geteuid() == 0:
            args.append("--allow-root")
        self.log = open(os.path.join(directory, "quatd.log"), "w")
        self.proc = harness.subprocess.Popen(args, stdout=self.log, stderr=harness.subprocess.STDOUT)
        harness.wait_for(self._accepts, 10, "quatd's socket")


async def count_updates(url, seconds):
    async with websockets.connect(url, subprotocols=["quatd-web.v1"], max_size=None) as ws:
        await harness.read_until(ws, lambda m: '"orientation"' in m, 10)
        n = 0
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                m = await asyncio.wait_for(ws.recv(), max(0.01, end - time.monotonic()))
            except asyncio.TimeoutError:
                break
            n += '"orientation"' in m
        return n / seconds


def page_frames(browser):
    """(animation frames the page ran, the main-thread ms they took) (data-frames...)."""
    v = browser.evaluate("(() => { const d = document.getElementById('orientation').dataset;"
                         " return [d.frames, d.frameWorkMs]; })()")
    return int(v[0] or 0), float(v[1] or 0.0)


def tree_cpu_seconds(root):
    """CPU seconds of `root` and every process below it (Chromium's renderer and GPU processes)."""
    parent = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parent[int(entry)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                pass
    total, todo = 0.0, [root]
    while todo:
        pid = todo.pop()
        try:
            total += cpu_seconds(pid)
        except OSError:
            continue
        todo.extend(p for p, pp in parent.items() if pp == pid)
    return total


def page_received(browser):
    """Orientation messages the page has received (data-received), drawn or not."""
    return int(browser.evaluate("document.getElementById('orientation').dataset.received") or 0)


def main():
    with tempfile.TemporaryDirectory() as d:
        daemon = SimDaemon(d)
        web = harness.Web(d, daemon.socket)
        browser = harness.Browser(d, web.url) if os.environ.get("QUATD_CHROMIUM") else None
        try:
            if browser:
                harness.wait_for(lambda: browser.orientation()[0] > 0, 30, "the page's first update")
            time.sleep(1)
            web_cpu0, quatd_cpu0, t0 = cpu_seconds(web.proc.pid), cpu_seconds(daemon.proc.pid), time.monotonic()
            page0 = browser.orientation()[0] if browser else 0
            received0 = page_received(browser) if browser else 0
            frames0, work0 = page_frames(browser) if browser else (0, 0.0)
            browser_cpu0 = tree_cpu_seconds(browser.proc.pid) if browser else 0.0

            async def all_clients():
                return await asyncio.gather(*[count_updates(web.ws, SECONDS) for _ in range(CLIENTS)])
            rates = asyncio.new_event_loop().run_until_complete(all_clients())
            elapsed = time.monotonic() - t0
            web_cpu = (cpu_seconds(web.proc.pid) - web_cpu0) / elapsed * 100
            quatd_cpu = (cpu_seconds(daemon.proc.pid) - quatd_cpu0) / elapsed * 100
            page_rate = (browser.orientation()[0] - page0) / elapsed if browser else float("nan")
            received_rate = ((page_received(browser) - received0) / elapsed if browser
                             else float("nan"))
            frames1, work1 = page_frames(browser) if browser else (0, 0.0)
            frame_rate = (frames1 - frames0) / elapsed if browser else float("nan")
            work_per_frame = ((work1 - work0) / (frames1 - frames0) if frames1 > frames0
                              else float("nan"))
            browser_cpu = ((tree_cpu_seconds(browser.proc.pid) - browser_cpu0) / elapsed * 100
                           if browser else float("nan"))
            print(json.dumps({
                "input_hz": INPUT_HZ, "web_rate_hz": 60, "ws_clients": CLIENTS,
                "browsers": 1 if browser else 0, "seconds": round(elapsed, 1),
                "ws_client_updates_hz_min": round(min(rates), 1),
                "ws_client_updates_hz_mean": round(sum(rates) / len(rates), 1),
                "browser_receives_hz": round(received_rate, 1),
                "browser_draws_hz": round(page_rate, 1),
                "browser_window": os.environ.get("QUATD_CHROMIUM_WINDOW", "1280,800"),
                "browser_extra_flags": os.environ.get("QUATD_CHROMIUM_FLAGS", ""),
                "browser_frames_hz": round(frame_rate, 1),
                "page_main_thread_ms_per_frame": round(work_per_frame, 2),
                "browser_cpu_pct_all_processes": round(browser_cpu, 1),
                "load_average_1min": os.getloadavg()[0], "cpus": os.cpu_count(),
                "quatd_web_cpu_pct": round(web_cpu, 1), "quatd_cpu_pct": round(quatd_cpu, 1),
                "quatd_web_rss_kib": web.rss_kib()}, indent=1))
        finally:
            if browser:
                browser.stop()
            web.stop()
            daemon.stop()


if __name__ == "__main__":
    main()
