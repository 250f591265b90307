#!/usr/bin/env python3
"""A development stand-in for `rotorstate serve`: serves the monitor page's assets and speaks the
contract's Foxglove WebSocket protocol (docs/live.md, "Endpoints") with
synthetic data, so the page can be built and checked in headless Chromium without the real server.

Python standard library only (asyncio; the WebSocket framing of RFC 6455 is written out below).

    python3 crates/rotorstate-live/web/dev/mock_server.py --http 127.0.0.1:8080 [--blades 5]
        [--modes 4] [--monitor-hz 100] [--token T] [--port-file FILE] [--duration S]

The synthetic rotor: B blades of radius 8 m (the bittanti-lovera preset's size), 4.30 rev/s; blade
b's modal positions are q_k(t) = coning_k + a1_k cos(psi_b) + b2_k sin(2 psi_b) + small noise with
psi_b = psi + 2 pi (b-1)/B, i.e. 1/rev and 2/rev flapping; the harmonics per rev it advertises
once per revolution are the exact amplitudes of those terms.
"""

import argparse
import asyncio
import base64
import hashlib
import json
import math
import os
import random
import struct
import time
from pathlib import Path

WEB = Path(__file__).resolve().parent.parent
GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
ASSETS = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/monitor.js": ("monitor.js", "text/javascript; charset=utf-8"),
    "/monitor.css": ("monitor.css", "text/css; charset=utf-8"),
    "/vendor/uPlot.iife.min.js": ("vendor/uPlot.iife.min.js", "text/javascript; charset=utf-8"),
    "/vendor/uPlot.min.css": ("vendor/uPlot.min.css", "text/css; charset=utf-8"),
    "/vendor/uPlot.LICENSE": ("vendor/uPlot.LICENSE", "text/plain; charset=utf-8"),
}
HARMONICS = 6  # per rev 0..H


class Rotor:
    """The synthetic rotor and the counters /status reports."""

    def __init__(self, blades, modes, monitor_hz):
        self.blades, self.modes, self.monitor_hz = blades, modes, monitor_hz
        self.radius, self.hinge, self.root = 8.0, 0.30, 1.2
        self.speed_hz = 27.0 / (2 * math.pi)
        n = 41
        self.span = [self.hinge + (self.radius - self.hinge) * i / (n - 1) for i in range(n)]
        self.shapes = [[self.shape(k, r) for r in self.span] for k in range(modes)]
        # 1/rev and 2/rev flapping, in modal units: the shapes are R eta(r) metres per unit q (the
        # core's z = R eta q, as rotorstate serve sends them), so q = tip deflection / R.
        pad = [0.0] * max(0, modes - 4)
        self.coning = [w / self.radius for w in (0.35, 0.04, -0.01, 0.004)][:modes] + pad
        self.a1 = [w / self.radius for w in (0.12, 0.02, 0.006, 0.002)][:modes] + pad
        self.b2 = [w / self.radius for w in (0.05, 0.03, 0.004, 0.001)][:modes] + pad
        self.start = time.time()
        self.seq = 0
        self.received = 0
        self.revolution = 0
        self.rng = random.Random(1)

    def shape(self, k, r):
        """Mode shape k at radius r in metres per unit q: R eta(r), eta = 1 at the tip; a rigid
        flap about the hinge, then bending shapes with k nodes."""
        x = (r - self.hinge) / (self.radius - self.hinge)
        if k == 0:
            return self.radius * x
        return self.radius * math.sin((k + 0.5) * math.pi * x) * x / math.sin((k + 0.5) * math.pi)

    def azimuth(self, t):
        return (2 * math.pi * self.speed_hz * t) % (2 * math.pi)

    def q(self, b, k, psi):
        pb = psi + 2 * math.pi * b / self.blades
        return (self.coning[k] + self.a1[k] * math.cos(pb) + self.b2[k] * math.sin(2 * pb)
                + 0.0002 * self.rng.gauss(0, 1))

    def geometry(self):
        return {"blades": self.blades, "modes": self.modes, "radius_m": self.radius,
                "root_m": self.root, "span_m": self.span, "shapes": self.shapes,
                "mode_frequencies_hz": [self.speed_hz * f for f in (1.03, 2.70, 5.12, 8.51)][:self.modes],
                "rotor_speed_hz": self.speed_hz, "sample_rate_hz": 1000.0}

    def harmonics(self, b, t):
        amp = []
        for k in range(self.modes):
            row = [0.0] * (HARMONICS + 1)
            row[0] = abs(self.coning[k])
            row[1] = abs(self.a1[k])
            row[2] = abs(self.b2[k])
            for h in range(3, HARMONICS + 1):
                row[h] = 0.0001 / h
            amp.append(row)
        return {"revolution": self.revolution, "time_s": t,
                "per_rev": list(range(HARMONICS + 1)), "amplitude": amp}

    def status(self, clients):
        return {"version": "mock", "uptime_s": time.time() - self.start,
                "input": "mock://synthetic", "method": "inverse", "blades": self.blades,
                "modes": self.modes, "sensors": 4, "scans_received": self.received,
                "scans_lost": 0, "scans_late": 0, "scans_duplicate": 0, "scans_malformed": 0,
                "estimator_resets": 0, "rotor_speed_hz": self.speed_hz,
                "latency_us": {"p50": 11.0, "p99": 23.5, "p999": 41.0, "max": 90.0},
                "subscribers": 0, "ws_clients": clients, "ws_frames_dropped": 0, "recording": None}


class Hub:
    """Every connected WebSocket client with its subscriptions; the producer loop."""

    def __init__(self, rotor):
        self.rotor = rotor
        self.clients = set()
        self.channels = []
        topics = [("/rotor/geometry", "rotorstate.Geometry"), ("/rotor/state", "rotorstate.RotorState"),
                  ("/status", "rotorstate.Status")]
        for b in range(1, rotor.blades + 1):
            topics.append((f"/blade/{b}/modes", "rotorstate.BladeModes"))
            topics.append((f"/blade/{b}/harmonics", "rotorstate.Harmonics"))
        for i, (topic, schema) in enumerate(topics, start=1):
            self.channels.append({"id": i, "topic": topic, "encoding": "json", "schemaName": schema,
                                  "schema": json.dumps({"type": "object"}),
                                  "schemaEncoding": "jsonschema"})
        self.by_topic = {c["topic"]: c["id"] for c in self.channels}

    async def publish(self, topic, payload):
        cid = self.by_topic[topic]
        data = json.dumps(payload, separators=(",", ":")).encode()
        now = time.time_ns()
        for c in list(self.clients):
            for sid, ch in c.subs.items():
                if ch == cid:
                    await c.send(0x2, b"\x01" + struct.pack("<IQ", sid, now) + data)

    async def run(self, duration):
        r = self.rotor
        dt = 1.0 / r.monitor_hz
        batch_every = 1.0 / 30.0
        t0 = time.monotonic()
        next_status = 0.0
        last_rev = 0
        pending = []  # (seq, t, psi)
        sim_t = 0.0
        while duration is None or time.monotonic() - t0 < duration:
            await asyncio.sleep(batch_every)
            now = time.monotonic() - t0
            while sim_t + dt <= now:
                sim_t += dt
                r.seq += 1
                pending.append((r.seq, sim_t, r.azimuth(sim_t)))
            r.received = int(now * 1000)  # the rig's 1 kHz scans
            if not pending:
                continue
            for b in range(r.blades):
                pos = [[r.q(b, k, p) for (_, _, p) in pending] for k in range(r.modes)]
                vel = [[0.0 for _ in pending] for _ in range(r.modes)]
                await self.publish(f"/blade/{b + 1}/modes", {
                    "seq": [s for (s, _, _) in pending], "time_s": [t for (_, t, _) in pending],
                    # each blade's own azimuth, psi + 2 pi (b-1)/B wrapped, as rotorstate serve sends it
                    "azimuth_rad": [(p + 2 * math.pi * b / r.blades) % (2 * math.pi) for (_, _, p) in pending],
                    "position": pos,
                    "velocity": vel, "valid": [True for _ in pending]})
            s, t, p = pending[-1]
            await self.publish("/rotor/state", {"time_s": t, "azimuth_rad": p,
                                                "rotor_speed_hz": r.speed_hz})
            pending = []
            rev = int(sim_t * r.speed_hz)
            if rev != last_rev:
                last_rev = rev
                r.revolution = rev
                for b in range(r.blades):
                    await self.publish(f"/blade/{b + 1}/harmonics", r.harmonics(b, sim_t))
            if now >= next_status:
                next_status = now + 0.5
                await self.publish("/status", r.status(len(self.clients)))


class Client:
    def __init__(self, hub, reader, writer):
        self.hub, self.reader, self.writer = hub, reader, writer
        self.subs = {}

    async def send(self, opcode, payload):
        n = len(payload)
        if n < 126:
            head = struct.pack("!BB", 0x80 | opcode, n)
        elif n < 65536:
            head = struct.pack("!BBH", 0x80 | opcode, 126, n)
        else:
            head = struct.pack("!BBQ", 0x80 | opcode, 127, n)
        try:
            self.writer.write(head + payload)
            await asyncio.wait_for(self.writer.drain(), 2.0)
        except (ConnectionError, asyncio.TimeoutError):
            self.hub.clients.discard(self)

    async def read_frame(self):
        b0, b1 = await self.reader.readexactly(2)
        opcode, n = b0 & 0x0F, b1 & 0x7F
        if n == 126:
            (n,) = struct.unpack("!H", await self.reader.readexactly(2))
        elif n == 127:
            (n,) = struct.unpack("!Q", await self.reader.readexactly(8))
        mask = await self.reader.readexactly(4) if b1 & 0x80 else b"\0\0\0\0"
        data = bytearray(await self.reader.readexactly(n))
        for i in range(n):
            data[i] ^= mask[i % 4]
        return opcode, bytes(data)

    async def serve(self):
        hub = self.hub
        await self.send(0x1, json.dumps({"op": "serverInfo", "name": "rotorstate-mock",
                                         "capabilities": [], "supportedEncodings": [],
                                         "metadata": {}, "sessionId": str(os.getpid())}).encode())
        await self.send(0x1, json.dumps({"op": "advertise", "channels": hub.channels}).encode())
        hub.clients.add(self)
        try:
            while True:
                opcode, data = await self.read_frame()
                if opcode == 0x8:
                    await self.send(0x8, b"")
                    break
                if opcode == 0x9:
                    await self.send(0xA, data)
                    continue
                if opcode != 0x1:
                    continue
                msg = json.loads(data)
                if msg.get("op") == "subscribe":
                    for s in msg["subscriptions"]:
                        self.subs[s["id"]] = s["channelId"]
                        if s["channelId"] == hub.by_topic["/rotor/geometry"]:
                            payload = json.dumps(hub.rotor.geometry()).encode()
                            await self.send(0x2, b"\x01" + struct.pack("<IQ", s["id"], time.time_ns())
                                            + payload)
                elif msg.get("op") == "unsubscribe":
                    for sid in msg["subscriptionIds"]:
                        self.subs.pop(sid, None)
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        finally:
            hub.clients.discard(self)
            self.writer.close()


def http_response(writer, code, reason, body, ctype="text/plain; charset=utf-8"):
    writer.write(f"HTTP/1.1 {code} {reason}\r\nContent-Type: {ctype}\r\nContent-Length: {len(body)}\r\n"
                 f"Cache-Control: no-store\r\nConnection: close\r\n\r\n".encode() + body)


async def handle(hub, token, reader, writer):
    try:
        head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), 5.0)
    except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, asyncio.TimeoutError):
        writer.close()
        return
    lines = head.decode("latin-1").split("\r\n")
    method, target, _ = lines[0].split(" ", 2)
    headers = {}
    for line in lines[1:]:
        if ":" in line:
            k, v = line.split(":", 1)
            headers[k.strip().lower()] = v.strip()
    path, _, query = target.partition("?")
    params = dict(p.partition("=")[::2] for p in query.split("&") if p)
    if token is not None and params.get("token") != token:
        http_response(writer, 401, "Unauthorized", b"token required\n")
    elif path == "/ws" and headers.get("upgrade", "").lower() == "websocket":
        protocols = [p.strip() for p in headers.get("sec-websocket-protocol", "").split(",")]
        if "foxglove.websocket.v1" not in protocols:
            http_response(writer, 400, "Bad Request", b"subprotocol foxglove.websocket.v1 required\n")
        else:
            accept = base64.b64encode(hashlib.sha1((headers["sec-websocket-key"] + GUID).encode()).digest())
            writer.write(b"HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                         b"Sec-WebSocket-Accept: " + accept + b"\r\n"
                         b"Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n")
            await writer.drain()
            await Client(hub, reader, writer).serve()
            return
    elif path == "/api/status":
        http_response(writer, 200, "OK", json.dumps(hub.rotor.status(len(hub.clients))).encode(),
                      "application/json")
    elif path in ASSETS:
        name, ctype = ASSETS[path]
        http_response(writer, 200, "OK", (WEB / name).read_bytes(), ctype)
    else:
        http_response(writer, 404, "Not Found", b"not found\n")
    try:
        await writer.drain()
    except ConnectionError:
        pass
    writer.close()


async def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--http", default="127.0.0.1:8080", help="address to serve on (port 0: any free port)")
    ap.add_argument("--blades", type=int, default=5)
    ap.add_argument("--modes", type=int, default=4)
    ap.add_argument("--monitor-hz", type=float, default=100.0)
    ap.add_argument("--token", default=None, help="require ?token=T on every request")
    ap.add_argument("--port-file", default=None, help="write the bound port to this file")
    ap.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    a = ap.parse_args()
    host, port = a.http.rsplit(":", 1)
    hub = Hub(Rotor(a.blades, a.modes, a.monitor_hz))
    server = await asyncio.start_server(lambda r, w: handle(hub, a.token, r, w), host, int(port))
    bound = server.sockets[0].getsockname()[1]
    if a.port_file:
        Path(a.port_file).write_text(f"{bound}\n")
    print(f"mock rotorstate serve: http://{host}:{bound}/", flush=True)
    async with server:
        await hub.run(a.duration)


if __name__ == "__main__":
    try:
        asyncio.run(main())
    except KeyboardInterrupt:
        pass
