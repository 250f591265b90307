#!/usr/bin/env python3
"""Open the monitor page in headless Chromium and read it back through the DevTools protocol:
the connection state, the counters, every plot's data-points and the page's frames per second;
optionally a screenshot. Python standard library only.

    python3 crates/rotorstate-live/web/dev/check_page.py [--url http://127.0.0.1:PORT/]
        [--seconds 8] [--screenshot docs/img/monitor.png] [--size 1400,1000]

Without --url it starts dev/mock_server.py on a free loopback port for the run. Prints one JSON
document per reading and exits 0 when the page is connected, scans-received rose between the first
and last reading and every plot has data-points > 0; 1 otherwise. Every wait is bounded.
"""

import argparse
import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

HERE = Path(__file__).resolve().parent

READBACK = """JSON.stringify({
  connection: (document.getElementById('connection')||{}).textContent,
  scans_received: (document.getElementById('scans-received')||{}).textContent,
  scans_lost: (document.getElementById('scans-lost')||{}).textContent,
  scans_malformed: (document.getElementById('scans-malformed')||{}).textContent,
  latency_p99: (document.getElementById('latency-p99')||{}).textContent,
  rotor_speed: (document.getElementById('rotor-speed')||{}).textContent,
  fps: document.body.getAttribute('data-fps'),
  frame_work_ms: document.body.getAttribute('data-frame-work-ms'),
  chart_hz: document.body.getAttribute('data-chart-hz'),
  plots: [...document.querySelectorAll('.plot')].map(e => [e.getAttribute('data-kind'), +e.getAttribute('data-points')])
})"""


class Cdp:
    """A minimal DevTools-protocol client over a WebSocket (RFC 6455, client frames masked)."""

    def __init__(self, ws_url, timeout=10.0):
        rest = ws_url.split("://", 1)[1]
        hostport, path = rest.split("/", 1)
        host, port = hostport.rsplit(":", 1)
        self.sock = socket.create_connection((host, int(port)), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("DevTools closed during the handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise RuntimeError(f"DevTools refused the WebSocket: {head[:200]!r}")
        self.buf = head.split(b"\r\n\r\n", 1)[1]
        self.next_id = 1

    def _recv_exact(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise RuntimeError("DevTools connection closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def _read_message(self):
        data = b""
        while True:
            b0, b1 = self._recv_exact(2)
            n = b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack("!H", self._recv_exact(2))
            elif n == 127:
                (n,) = struct.unpack("!Q", self._recv_exact(8))
            data += self._recv_exact(n)
            if b0 & 0x80:
                return data

    def call(self, method, params=None, timeout=20.0):
        mid = self.next_id
        self.next_id += 1
        payload = json.dumps({"id": mid, "method": method, "params": params or {}}).encode()
        mask = os.urandom(4)
        n = len(payload)
        head = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack("!H", n)
                                if n < 65536 else bytes([0x80 | 127]) + struct.pack("!Q", n))
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = json.loads(self._read_message())
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]
        raise TimeoutError(method)

    def evaluate(self, expr):
        r = self.call("Runtime.evaluate", {"expression": expr, "returnByValue": True})
        return r["result"].get("value")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(pred, seconds, step=0.1):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(step)
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--url", default=None)
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--screenshot", default=None)
    ap.add_argument("--size", default="1400,1000")
    ap.add_argument("--eval", default=None, help="JavaScript to run in the page once it is open (experiments)")
    ap.add_argument("--chromium", default=shutil.which("chromium") or "/usr/bin/chromium")
    a = ap.parse_args()
    procs = []
    tmp = tempfile.mkdtemp(prefix="rotorstate-page-")
    try:
        url = a.url
        if url is None:
            pf = Path(tmp) / "port"
            procs.append(subprocess.Popen([sys.executable, str(HERE / "mock_server.py"), "--http", "127.0.0.1:0",
                                           "--port-file", str(pf), "--duration", str(a.seconds + 60)],
                                          stdout=subprocess.DEVNULL))
            if not wait_for(lambda: pf.exists() and pf.read_text().strip(), 10):
                raise RuntimeError("the mock server did not start within 10 s")
            url = f"http://127.0.0.1:{pf.read_text().strip()}/"
        dport = free_port()
        chrome = subprocess.Popen([a.chromium, "--headless", "--no-sandbox", "--disable-gpu",
                                   "--disable-background-networking", "--disable-component-update",
                                   "--disable-sync", "--no-first-run", "--hide-scrollbars",
                                   f"--window-size={a.size}", f"--remote-debugging-port={dport}",
                                   f"--user-data-dir={tmp}/profile", url],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        procs.append(chrome)

        def page_ws():
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{dport}/json/list", timeout=2) as r:
                    for t in json.load(r):
                        if t.get("type") == "page" and t.get("url", "").startswith(url.split("?")[0]):
                            return t["webSocketDebuggerUrl"]
            except OSError:
                return None
            return None

        ws = wait_for(page_ws, 20, 0.2)
        if not ws:
            raise RuntimeError("no DevTools page target within 20 s")
        cdp = Cdp(ws)
        cdp.call("Performance.enable")
        if a.eval:
            time.sleep(1.0)
            cdp.evaluate(a.eval)
        readings = []
        prev_metrics = None
        t_end = time.monotonic() + a.seconds
        while True:
            time.sleep(min(2.0, max(0.0, t_end - time.monotonic())))
            r = json.loads(cdp.evaluate(READBACK))
            m = {x["name"]: x["value"] for x in cdp.call("Performance.getMetrics")["metrics"]}
            if prev_metrics is not None:
                span = m["Timestamp"] - prev_metrics["Timestamp"]
                # main-thread share of wall time: scripts, style, layout, and all tasks
                r["main_thread"] = {k: round((m[k] - prev_metrics[k]) / span, 3) for k in
                                    ("TaskDuration", "ScriptDuration", "RecalcStyleDuration",
                                     "LayoutDuration") if k in m}
            prev_metrics = m
            readings.append(r)
            print(json.dumps(r), flush=True)
            if time.monotonic() >= t_end:
                break
        if a.screenshot:
            shot = cdp.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True})
            Path(a.screenshot).parent.mkdir(parents=True, exist_ok=True)
            Path(a.screenshot).write_bytes(base64.b64decode(shot["data"]))
            print(f"screenshot: {a.screenshot}", flush=True)
        first, last = readings[0], readings[-1]
        def num(s):
            try:
                return float(s)
            except (TypeError, ValueError):
                return -1.0
        ok = (last["connection"] == "connected"
              and num(last["scans_received"]) > max(0.0, num(first["scans_received"]))
              and len(last["plots"]) > 0 and all(p[1] > 0 for p in last["plots"]))
        print("PASS" if ok else "FAIL", flush=True)
        return 0 if ok else 1
    finally:
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
