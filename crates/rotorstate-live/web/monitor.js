// rotorstate live monitor (docs/live-page.md). Plain JS, no build step; uPlot is the only library.
//
// Data path: WebSocket (Foxglove protocol v1, JSON) -> decode -> preallocated typed-array rings
// (one per blade) -> drawn once per animation frame. A message never touches the DOM; a frame
// redraws only what changed since the previous frame, and writes text only when it differs.
//
// Page URL parameters: token (passed on to the WebSocket), window (seconds shown, default 10),
// ws (a WebSocket URL to use instead of ws(s)://<host>/ws, for development).
"use strict";

(function () {
  const params = new URLSearchParams(location.search);
  const WINDOW_S = clampNum(parseFloat(params.get("window")), 1, 120, 10);
  const MAX_RATE_HZ = 400; // ring capacity covers WINDOW_S at up to this monitor rate
  // diagnostics: ?draw=disk,flap,harm draws only the parts named (to measure what a frame costs)
  const DRAW = new Set((params.get("draw") || "disk,flap,harm").split(","));
  const SIDE_FRACTION = 0.24; // the side view's height as a fraction of the disk view's width
  const LINE_W = clampNum(parseFloat(params.get("lw")), 0.5, 4, 1);
  const DISPLAY_DELAY_S = 0.08; // the disk view plays the stream back this far behind the newest sample
  const MODE_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];
  const BLADE_COLORS = ["#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6", "#9a6324"];

  function clampNum(v, lo, hi, dflt) {
    return Number.isFinite(v) ? Math.min(hi, Math.max(lo, v)) : dflt;
  }
  function nextPow2(n) {
    let p = 1;
    while (p < n) p *= 2;
    return p;
  }

  // ---------------------------------------------------------------- state
  const state = {
    connection: "connecting",
    channels: new Map(), // channel id -> topic
    subs: new Map(), // subscription id -> handler(payload)
    geometry: null, // /rotor/geometry payload with shapes as Float64Arrays
    rotor: null, // latest /rotor/state {time_s, azimuth_rad, rotor_speed_hz}
    status: null, // latest /status
    statusDirty: false,
    blades: new Map(), // blade number -> Blade
    bladeCount: 0,
    messages: 0,
    decodeErrors: 0,
    clock: null, // the disk view's playback clock (displayTime)
  };

  // A blade's ring of the last samples: time, azimuth and K positions, each written twice (at i and
  // i + C) so the newest n samples are always one contiguous subarray: no copy when drawing.
  class Ring {
    constructor(modes, capacity) {
      this.C = capacity;
      this.K = modes;
      this.head = 0; // samples written
      this.t = new Float64Array(2 * capacity);
      this.psi = new Float64Array(2 * capacity);
      this.q = [];
      for (let k = 0; k < modes; k++) this.q.push(new Float64Array(2 * capacity));
    }
    push(t, psi, pos, j) {
      const C = this.C;
      const i = this.head % C;
      this.t[i] = this.t[i + C] = t;
      this.psi[i] = this.psi[i + C] = psi;
      for (let k = 0; k < this.K; k++) {
        const v = pos[k][j];
        const prev = this.head > 0 ? this.q[k][((this.head - 1) % C) + C] : 0;
        const x = typeof v === "number" && Number.isFinite(v) ? v : prev;
        this.q[k][i] = this.q[k][i + C] = x;
      }
      this.head++;
    }
    get length() {
      return Math.min(this.head, this.C);
    }
    // [start, end) in the doubled arrays of the newest `length` samples, oldest first
    span() {
      const n = this.length;
      const end = (this.head % this.C) + this.C;
      return [end - n, end];
    }
    lastTime() {
      return this.head > 0 ? this.t[((this.head - 1) % this.C) + this.C] : NaN;
    }
  }

  class Blade {
    constructor(b) {
      this.b = b;
      this.ring = null;
      this.dirty = false;
      this.chart = null;
      this.el = null;
      this.harm = null; // latest harmonics payload
      this.harmDirty = false;
      this.harmChart = null;
      this.shown = 0;
      this.drawnAt = -Infinity; // performance.now() of the chart's last redraw
      this.invalid = 0;
      this.resets = 0;
    }
  }

  function blade(b) {
    let bl = state.blades.get(b);
    if (!bl) {
      bl = new Blade(b);
      state.blades.set(b, bl);
    }
    return bl;
  }

  // ---------------------------------------------------------------- message handlers
  function onModes(b, m) {
    const bl = blade(b);
    const pos = m.position;
    if (!Array.isArray(pos) || !Array.isArray(m.time_s)) throw new Error("modes: no position/time_s");
    const K = pos.length;
    if (!bl.ring || bl.ring.K !== K) bl.ring = new Ring(K, nextPow2(Math.ceil(WINDOW_S * MAX_RATE_HZ)));
    const n = m.time_s.length;
    const az = Array.isArray(m.azimuth_rad) ? m.azimuth_rad : null;
    const valid = Array.isArray(m.valid) ? m.valid : null;
    for (let j = 0; j < n; j++) {
      const t = m.time_s[j];
      if (!(typeof t === "number")) continue;
      if (t < bl.ring.lastTime()) {
        // the stream restarted (a new server or a replay from the start): begin a new window
        bl.ring = new Ring(K, bl.ring.C);
        bl.resets++;
      }
      bl.ring.push(t, az ? az[j] : NaN, pos, j);
      if (valid && valid[j] === false) bl.invalid++;
    }
    bl.dirty = true;
  }

  function onGeometry(g) {
    const shapes = g.shapes.map((row) => Float64Array.from(row));
    state.geometry = Object.assign({}, g, { shapes: shapes, span: Float64Array.from(g.span_m) });
    state.bladeCount = Math.max(state.bladeCount, g.blades | 0);
    disk.dirtyLayout = true;
  }

  function onStatus(s) {
    state.status = s;
    state.statusDirty = true;
  }

  function onRotor(r) {
    state.rotor = r;
    state.statusDirty = true;
  }

  function onHarmonics(b, h) {
    const bl = blade(b);
    bl.harm = h;
    bl.harmDirty = true;
  }

  function handlerFor(topic) {
    let m;
    if (topic === "/rotor/geometry") return onGeometry;
    if (topic === "/rotor/state") return onRotor;
    if (topic === "/status") return onStatus;
    if ((m = /^\/blade\/(\d+)\/modes$/.exec(topic))) {
      const b = +m[1];
      state.bladeCount = Math.max(state.bladeCount, b);
      return (p) => onModes(b, p);
    }
    if ((m = /^\/blade\/(\d+)\/harmonics$/.exec(topic))) {
      const b = +m[1];
      return (p) => onHarmonics(b, p);
    }
    return null;
  }

  // ---------------------------------------------------------------- WebSocket (Foxglove v1)
  let ws = null;
  let nextSubId = 1;
  let retryMs = 500;
  const decoder = new TextDecoder();

  function wsUrl() {
    if (params.get("ws")) return params.get("ws");
    const u = new URL("ws", location.href);
    u.protocol = location.protocol === "https:" ? "wss:" : "ws:";
    u.search = "";
    const token = params.get("token");
    if (token) u.searchParams.set("token", token);
    return u.toString();
  }

  function connect() {
    state.connection = "connecting";
    state.statusDirty = true;
    try {
      ws = new WebSocket(wsUrl(), "foxglove.websocket.v1");
    } catch (e) {
      state.connection = "error: " + e.message;
      setTimeout(connect, retryMs);
      return;
    }
    ws.binaryType = "arraybuffer";
    ws.onopen = () => {
      state.connection = "connected";
      state.statusDirty = true;
      retryMs = 500;
    };
    ws.onmessage = (ev) => {
      try {
        if (typeof ev.data === "string") onText(JSON.parse(ev.data));
        else onBinary(ev.data);
      } catch (e) {
        state.decodeErrors++;
        if (state.decodeErrors < 5) console.warn("rotorstate monitor: bad message:", e.message);
      }
    };
    ws.onclose = (ev) => {
      state.connection = "disconnected" + (ev.code === 1000 ? "" : " (" + ev.code + ")");
      state.statusDirty = true;
      state.subs.clear();
      state.channels.clear();
      ws = null;
      setTimeout(connect, retryMs);
      retryMs = Math.min(5000, retryMs * 2);
    };
  }

  function onText(msg) {
    if (msg.op === "serverInfo") {
      state.server = msg;
      state.statusDirty = true;
    } else if (msg.op === "advertise") {
      const subs = [];
      for (const ch of msg.channels || []) {
        if (state.channels.has(ch.id)) continue; // advertised again: already subscribed
        state.channels.set(ch.id, ch.topic);
        const h = handlerFor(ch.topic);
        if (!h) continue;
        const id = nextSubId++;
        state.subs.set(id, h);
        subs.push({ id: id, channelId: ch.id });
      }
      if (subs.length) ws.send(JSON.stringify({ op: "subscribe", subscriptions: subs }));
    } else if (msg.op === "unadvertise") {
      // the server withdrew channels: their subscriptions simply stop receiving
      for (const id of msg.channelIds || []) state.channels.delete(id);
    }
  }

  function onBinary(buf) {
    const dv = new DataView(buf);
    if (dv.byteLength < 13 || dv.getUint8(0) !== 1) return; // only messageData (opcode 1)
    const sub = dv.getUint32(1, true);
    const h = state.subs.get(sub);
    if (!h) return;
    state.messages++;
    h(JSON.parse(decoder.decode(new Uint8Array(buf, 13))));
  }

  // ---------------------------------------------------------------- DOM helpers (write only on change)
  const text = new Map();
  function setText(id, s) {
    if (text.get(id) === s) return;
    text.set(id, s);
    const el = document.getElementById(id);
    if (el) el.textContent = s;
  }
  function setAttr(el, name, v) {
    const s = String(v);
    if (el.getAttribute(name) !== s) el.setAttribute(name, s);
  }
  function fmtInt(n) {
    return typeof n === "number" ? String(Math.round(n)) : "–";
  }

  // ---------------------------------------------------------------- flap charts (uPlot)
  const flapsEl = document.getElementById("flaps");

  function chartWidth(el) {
    return Math.max(240, Math.floor((el.clientWidth || 600) - 10));
  }

  function makeFlapChart(bl) {
    const K = bl.ring.K;
    const el = document.createElement("div");
    el.className = "plot flap";
    el.setAttribute("data-kind", "flap-" + bl.b);
    el.setAttribute("data-points", "0");
    // keep the blades in order whatever order their first messages came in
    const after = [...flapsEl.children].find((c) => +c.dataset.blade > bl.b);
    el.dataset.blade = String(bl.b);
    flapsEl.insertBefore(el, after || null);
    const series = [{ label: "t (s)", value: (u, v) => (v == null ? "–" : v.toFixed(3)) }];
    for (let k = 0; k < K; k++) {
      series.push({
        label: "q" + (k + 1),
        stroke: MODE_COLORS[k % MODE_COLORS.length],
        width: LINE_W,
        points: { show: false },
        value: (u, v) => (v == null ? "–" : v.toFixed(4)),
      });
    }
    const opts = {
      title: "blade " + bl.b,
      width: chartWidth(flapsEl),
      height: 150,
      pxAlign: 0,
      cursor: { drag: { x: false, y: false } },
      legend: { live: false },
      scales: { x: { time: false } },
      axes: [
        {
          size: 28,
          space: 60,
          incrs: [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 30, 60],
          // ticks at whole increments before the newest sample, not of the absolute time
          splits: (u, ai, min, max, incr) => {
            const last = bl.ring ? bl.ring.lastTime() : max;
            const out = [];
            for (let i = Math.ceil((min - last) / incr); last + i * incr <= max + 1e-9 && out.length < 200; i++)
              out.push(last + i * incr);
            return out;
          },
          values: (u, splits) => {
            const last = bl.ring ? bl.ring.lastTime() : 0;
            return splits.map((v) => {
              const d = Math.round((v - last) * 10) / 10; // s before the newest sample
              return d === 0 ? "0" : Number.isInteger(d) ? d.toFixed(0) : d.toFixed(1);
            });
          },
        },
        { size: 58, label: "q (modal)", labelSize: 14, values: (u, splits) => splits.map((v) => v.toPrecision(2)) },
      ],
      series: series,
    };
    const empty = [new Float64Array(0)];
    for (let k = 0; k < K; k++) empty.push(new Float64Array(0));
    bl.chart = new uPlot(opts, empty, el);
    bl.el = el;
  }

  function drawFlap(bl) {
    if (!bl.ring) return;
    if (!bl.chart || bl.chart.series.length !== bl.ring.K + 1) {
      if (bl.chart) {
        bl.chart.destroy();
        bl.el.remove();
      }
      makeFlapChart(bl);
    }
    if (!bl.dirty) return;
    bl.dirty = false;
    const r = bl.ring;
    let [s, e] = r.span();
    const tEnd = r.t[e - 1];
    // first sample inside the window (binary search: time is increasing within a ring)
    let lo = s,
      hi = e - 1;
    const t0 = tEnd - WINDOW_S;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (r.t[mid] < t0) lo = mid + 1;
      else hi = mid;
    }
    s = lo;
    const data = [r.t.subarray(s, e)];
    for (let k = 0; k < r.K; k++) data.push(r.q[k].subarray(s, e));
    bl.chart.setData(data);
    bl.shown = e - s;
    setAttr(bl.el, "data-points", bl.shown);
  }

  // Redraw at most FLAPS_PER_FRAME charts a frame, the longest-waiting first: the blades' batches
  // arrive together, and redrawing all of them in one frame would make that frame miss its slot.
  const FLAPS_PER_FRAME = clampNum(parseInt(params.get("fpf"), 10), 1, 64, 2);
  // and redraw one chart at most CHART_HZ times a second (the stream's batches come ~30 a second)
  // When frames are missed (a slow machine, software rendering) the charts give way, not the
  // rotor view: each second, below 57 fps the chart rate drops by a quarter (to CHART_HZ_MIN at
  // least), at 59 fps or more it climbs back towards CHART_HZ.
  const CHART_HZ = clampNum(parseFloat(params.get("chartHz")), 1, 240, 30);
  const CHART_HZ_MIN = Math.min(CHART_HZ, 8);
  let chartHz = CHART_HZ;
  function adaptChartRate(fpsNow) {
    if (fpsNow < 57) chartHz = Math.max(CHART_HZ_MIN, chartHz * 0.75);
    else if (fpsNow >= 59) chartHz = Math.min(CHART_HZ, chartHz * 1.1 + 0.5);
    return chartHz;
  }
  let flapTurn = 0;
  function drawFlaps(now) {
    const list = flapList;
    if (list.length !== state.blades.size) {
      list.length = 0;
      for (const bl of state.blades.values()) list.push(bl);
    }
    const n = list.length;
    let done = 0,
      last = -1;
    for (let i = 0; i < n && done < FLAPS_PER_FRAME; i++) {
      const j = (flapTurn + i) % n;
      const bl = list[j];
      if (bl.ring && (!bl.chart || (bl.dirty && now - bl.drawnAt >= 1000 / chartHz - 2))) {
        bl.drawnAt = now;
        drawFlap(bl);
        done++;
        last = j;
      }
    }
    if (done) flapTurn = (last + 1) % n;
  }
  const flapList = [];

  // ---------------------------------------------------------------- harmonics (uPlot bars)
  const harmEl = document.getElementById("harmonics");

  function makeHarmChart(bl, K) {
    const el = document.createElement("div");
    el.className = "harm";
    el.dataset.blade = String(bl.b);
    const after = [...harmEl.children].find((c) => +c.dataset.blade > bl.b);
    harmEl.insertBefore(el, after || null);
    const group = 0.8; // width of one per-rev group of K bars, in per-rev units
    const series = [{ label: "n/rev" }];
    for (let k = 0; k < K; k++) {
      series.push({
        label: "q" + (k + 1),
        stroke: MODE_COLORS[k % MODE_COLORS.length],
        fill: MODE_COLORS[k % MODE_COLORS.length] + "cc",
        width: 0,
        points: { show: false },
        paths: uPlot.paths.bars({
          disp: {
            x0: { unit: 1, values: (u) => u.data[0].map((x) => x - group / 2 + (k * group) / K) },
            size: { unit: 1, values: (u) => u.data[0].map(() => (group / K) * 0.9) },
          },
        }),
        value: (u, v) => (v == null ? "–" : v.toPrecision(3)),
      });
    }
    const opts = {
      title: "blade " + bl.b,
      width: harmWidth(),
      height: 130,
      legend: { show: bl.b === 1, live: false },
      cursor: { show: false },
      scales: { x: { time: false, range: (u, min, max) => [min - 0.5, max + 0.5] }, y: { range: (u, min, max) => [0, max > 0 ? max * 1.08 : 1] } },
      axes: [
        { size: 24, space: 20, incrs: [1], values: (u, splits) => splits.map((v) => (Number.isInteger(v) ? v + "" : "")) },
        { size: 50, values: (u, splits) => splits.map((v) => v.toPrecision(2)) },
      ],
      series: series,
    };
    const empty = [[]];
    for (let k = 0; k < K; k++) empty.push([]);
    bl.harmChart = new uPlot(opts, empty, el);
    bl.harmChart.K = K;
  }

  function harmWidth() {
    const w = (harmEl.clientWidth || 500) - 10;
    return Math.max(200, Math.floor(w));
  }

  function drawHarmonics() {
    let points = 0;
    for (const bl of state.blades.values()) {
      const h = bl.harm;
      if (!h) continue;
      const K = h.amplitude.length;
      if (!bl.harmChart || bl.harmChart.K !== K) {
        if (bl.harmChart) bl.harmChart.root.parentNode.remove();
        const wait = document.getElementById("harmonics-wait");
        if (wait) wait.remove();
        makeHarmChart(bl, K);
        bl.harmDirty = true;
      }
      if (bl.harmDirty) {
        bl.harmDirty = false;
        const data = [h.per_rev];
        for (let k = 0; k < K; k++) data.push(h.amplitude[k]);
        bl.harmChart.setData(data);
      }
      for (let k = 0; k < K; k++) points += h.amplitude[k].length;
    }
    setAttr(harmEl, "data-points", points);
  }

  // ---------------------------------------------------------------- the rotor disk (canvases)
  // Three opaque canvases in #disk: the background (the scale bar) drawn on a layout or a new
  // geometry; the top view and the side view, redrawn each frame. The top view's fixed parts (disk
  // outline, root, psi = 0, labels) are drawn once into an off-screen canvas and copied in with one
  // drawImage. (A CSS rotation of a pre-drawn rotor was tried: with software compositing it costs
  // more than redrawing, the compositor resampling a rotated layer every frame.)
  const disk = {
    el: document.getElementById("disk"),
    bg: null,
    top: null,
    topStatic: document.createElement("canvas"), // off-screen
    side: null,
    dpr: 1,
    w: 0,
    h: 0,
    dirtyLayout: true,
    lay: { R: NaN },
    staticFor: undefined, // the geometry the static canvases were drawn for
    points: 0,
    w_i: null, // scratch: deflection at the span points
    captionAt: -Infinity,
  };
  disk.bg = disk.el.querySelector("canvas");
  disk.bg.className = "disk-bg";
  for (const name of ["top", "side"]) {
    const c = document.createElement("canvas");
    c.className = "disk-" + name;
    disk.el.appendChild(c);
    disk[name] = c;
  }

  function sizeCanvas(c, x, y, w, h, alpha) {
    c.style.left = x + "px";
    c.style.top = y + "px";
    c.style.width = w + "px";
    c.style.height = h + "px";
    c.width = Math.round(w * disk.dpr);
    c.height = Math.round(h * disk.dpr);
    const ctx = c.getContext("2d", { alpha: alpha });
    ctx.setTransform(disk.dpr, 0, 0, disk.dpr, 0, 0);
    ctx.font = "12px system-ui, sans-serif";
    return ctx;
  }

  // Sizes and the one scale (px per metre) of both views and both axes: true to scale.
  function layoutDisk(g) {
    const W = Math.max(260, Math.floor(disk.el.clientWidth || 500));
    const pad = 26;
    const topSize = W - 2 * pad;
    const sideTop = pad + topSize + 20,
      sideH = Math.round(SIDE_FRACTION * W);
    const H = sideTop + sideH + 30;
    const R = g ? g.radius_m : 1;
    const s = topSize / (2 * R);
    disk.dpr = window.devicePixelRatio || 1;
    disk.w = W;
    disk.h = H;
    disk.el.style.height = H + "px";
    disk.lay = { R: g ? g.radius_m : NaN, pad, topSize, s, cx: W / 2, cy: pad + topSize / 2, sideTop, sideH, sideY: 0.7 * sideH, topH: sideTop };
    disk.bgCtx = sizeCanvas(disk.bg, 0, 0, W, H, false);
    disk.topCtx = sizeCanvas(disk.top, 0, 0, W, sideTop, false);
    disk.topStaticCtx = sizeCanvas(disk.topStatic, 0, 0, W, sideTop, false);
    disk.sideCtx = sizeCanvas(disk.side, 0, sideTop, W, sideH, false);
    disk.dirtyLayout = false;
    disk.staticFor = undefined;
  }

  function drawDiskStatic(g) {
    disk.staticFor = g;
    const L = disk.lay;
    const ctx = disk.bgCtx;
    const W = disk.w,
      H = disk.h;
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, W, H);
    const tc = disk.topStaticCtx;
    tc.fillStyle = "#fff";
    tc.fillRect(0, 0, W, L.topH);
    tc.fillStyle = "#777";
    if (!g) {
      tc.fillText("waiting for /rotor/geometry …", 12, 20);
      return;
    }
    const R = g.radius_m,
      s = L.s;
    tc.fillText("top view, anticlockwise", 4, 14);
    tc.strokeStyle = "#bbb";
    tc.lineWidth = 1;
    tc.beginPath();
    tc.arc(L.cx, L.cy, R * s, 0, 2 * Math.PI);
    tc.stroke();
    tc.beginPath();
    tc.arc(L.cx, L.cy, (g.root_m || 0) * s, 0, 2 * Math.PI);
    tc.stroke();
    tc.setLineDash([4, 4]);
    tc.beginPath();
    tc.moveTo(L.cx, L.cy);
    tc.lineTo(L.cx + R * s, L.cy);
    tc.stroke();
    tc.setLineDash([]);
    tc.fillText("ψ = 0 (aft)", L.cx + R * s - 62, L.cy + 14);
    // scale bar in metres, for both views and both axes
    const bar = niceBar(R / 3);
    const bx = L.pad,
      by = H - 12;
    ctx.strokeStyle = "#222";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(bx, by - 4);
    ctx.lineTo(bx, by);
    ctx.lineTo(bx + bar * s, by);
    ctx.lineTo(bx + bar * s, by - 4);
    ctx.stroke();
    ctx.fillStyle = "#222";
    ctx.fillText(bar + " m (both views, both axes)", bx + bar * s + 6, by);
  }

  // The top view: the fixed parts copied in, then each blade at its azimuth (psi = 0 aft, to the
  // right; anticlockwise seen from above, so psi = 90 deg is up).
  function drawTop(g, azimuths) {
    const L = disk.lay,
      tc = disk.topCtx;
    tc.setTransform(1, 0, 0, 1, 0, 0);
    tc.drawImage(disk.topStatic, 0, 0);
    tc.setTransform(disk.dpr, 0, 0, disk.dpr, 0, 0);
    if (!g) return;
    const s = L.s,
      R = g.radius_m,
      span = g.span,
      r0 = span[0],
      r1 = span[span.length - 1];
    tc.lineWidth = 3;
    for (let b = 1; b <= g.blades; b++) {
      const a = azimuths[b - 1];
      if (!Number.isFinite(a)) continue;
      const c = Math.cos(a),
        sn = Math.sin(a);
      const color = BLADE_COLORS[(b - 1) % BLADE_COLORS.length];
      tc.strokeStyle = color;
      tc.beginPath();
      tc.moveTo(L.cx + r0 * c * s, L.cy - r0 * sn * s);
      tc.lineTo(L.cx + r1 * c * s, L.cy - r1 * sn * s);
      tc.stroke();
      tc.fillStyle = color;
      tc.fillText(String(b), L.cx + 1.05 * R * c * s - 4, L.cy - 1.05 * R * sn * s + 4);
    }
  }

  // The display clock: plays the stream back DISPLAY_DELAY_S (of wall time) behind its newest
  // sample, advancing between messages at the stream's own pace (measured: 1 for a rig, 20 for a
  // replay at 20x), so the blades move smoothly at the frame rate however the messages are batched.
  // It never runs backwards, except when the stream restarts or jumps, when it starts again.
  function displayTime(nowS, newest) {
    if (!Number.isFinite(newest)) return NaN;
    let c = state.clock;
    if (!c || newest < c.newest || newest - c.newest > 5 * Math.max(1, c.rate)) {
      c = state.clock = { newest: newest, wall: nowS, rate: 1, shown: -Infinity };
    } else if (newest > c.newest) {
      const dw = nowS - c.wall;
      if (dw > 0.004) c.rate += 0.1 * (Math.min(1000, (newest - c.newest) / dw) - c.rate);
      c.newest = newest;
      c.wall = nowS;
    }
    let t = c.newest + c.rate * (nowS - c.wall - DISPLAY_DELAY_S);
    t = Math.min(t, c.newest);
    if (t < c.shown) t = c.shown;
    c.shown = t;
    return t;
  }

  // Interpolated (psi, q) of a ring at time t; returns false when the ring has nothing near t.
  function sampleAt(r, t, out) {
    const [s, e] = r.span();
    if (e - s < 1) return false;
    let lo = s,
      hi = e - 1;
    if (t >= r.t[hi]) lo = hi;
    else if (t <= r.t[lo]) hi = lo;
    else {
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (r.t[mid] <= t) lo = mid;
        else hi = mid;
      }
    }
    const dt = r.t[hi] - r.t[lo];
    const a = dt > 0 ? Math.min(1, Math.max(0, (t - r.t[lo]) / dt)) : 0;
    let dpsi = r.psi[hi] - r.psi[lo];
    if (dpsi < -Math.PI) dpsi += 2 * Math.PI;
    else if (dpsi > Math.PI) dpsi -= 2 * Math.PI;
    out.psi = r.psi[lo] + a * dpsi;
    for (let k = 0; k < r.K; k++) out.q[k] = r.q[k][lo] + a * (r.q[k][hi] - r.q[k][lo]);
    return true;
  }

  function niceBar(m) {
    const p = Math.pow(10, Math.floor(Math.log10(m)));
    for (const f of [5, 2, 1]) if (f * p <= m) return f * p;
    return p;
  }

  const scratch = { psi: 0, q: new Float64Array(16) };

  function drawDisk(nowS) {
    const g = state.geometry;
    if (disk.dirtyLayout || (g && disk.lay.R !== g.radius_m)) layoutDisk(g);
    if (disk.staticFor !== g) drawDiskStatic(g);
    const L = disk.lay;
    const ctx = disk.sideCtx;
    const W = disk.w;
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, W, L.sideH);
    if (!g) {
      drawTop(null, null);
      disk.points = 0;
      setAttr(disk.el, "data-points", 0);
      return;
    }
    const B = g.blades,
      span = g.span,
      N = span.length,
      s = L.s,
      cx = L.cx,
      sideY = L.sideY;
    if (!disk.w_i || disk.w_i.length !== N) disk.w_i = new Float64Array(N);
    ctx.fillStyle = "#777";
    ctx.fillText("side view below it: fore ←  → aft, flap up", 4, 12);
    ctx.strokeStyle = "#ccc";
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(cx - g.radius_m * s, sideY);
    ctx.lineTo(cx + g.radius_m * s, sideY);
    ctx.stroke();

    // newest time over the blades: the display clock follows it
    let newest = -Infinity;
    for (const bl of state.blades.values()) if (bl.ring) newest = Math.max(newest, bl.ring.lastTime());
    const td = displayTime(nowS, newest);

    let points = 0;
    let maxTip = 0;
    const az = disk.az || (disk.az = new Float64Array(64));
    az.fill(NaN);
    const q = scratch.q;
    for (let b = 1; b <= B; b++) {
      const bl = state.blades.get(b);
      if (!bl || !bl.ring || !Number.isFinite(td)) continue;
      if (!sampleAt(bl.ring, td, scratch)) continue;
      const K = Math.min(bl.ring.K, g.shapes.length);
      const psi = scratch.psi; // the blade's own azimuth, psi + 2 pi (b - 1) / B, as the server sends it
      if (b <= az.length) az[b - 1] = psi;
      const c = Math.cos(psi);
      const wi = disk.w_i;
      for (let i = 0; i < N; i++) {
        let w = 0;
        for (let k = 0; k < K; k++) w += g.shapes[k][i] * q[k];
        wi[i] = w;
      }
      maxTip = Math.max(maxTip, Math.abs(wi[N - 1]));
      const color = BLADE_COLORS[(b - 1) % BLADE_COLORS.length];
      // side view: horizontal = r cos psi (aft to the right), vertical = w(r), same metres per px
      ctx.strokeStyle = color;
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(cx, sideY);
      for (let i = 0; i < N; i++) ctx.lineTo(cx + span[i] * c * s, sideY - wi[i] * s);
      ctx.stroke();
      points += N;
      points += drawTipPath(bl, g, cx, sideY, s, color);
    }
    drawTop(g, az);
    if (nowS - disk.captionAt > 0.5) {
      disk.captionAt = nowS; // text changes relayout the page: twice a second is enough
      const tip = maxTip >= 0.1 ? maxTip.toFixed(2) + " m" : (maxTip * 1000).toPrecision(2) + " mm";
      setText("disk-caption", "R = " + g.radius_m + " m, " + B + " blades; largest tip flap " + tip);
    }
    disk.points = points;
    setAttr(disk.el, "data-points", points);
  }

  // The tip path of one blade over its last revolution in the side view (thin line).
  function drawTipPath(bl, g, cx, sideY, s, color) {
    const r = bl.ring;
    const [st, e] = r.span();
    const n = e - st;
    if (n < 2) return 0;
    const speed = (state.rotor && state.rotor.rotor_speed_hz) || g.rotor_speed_hz || 1;
    const tStart = r.t[e - 1] - 1 / speed;
    const N = g.span.length;
    const R = g.span[N - 1];
    const K = Math.min(r.K, g.shapes.length);
    const ctx = disk.sideCtx;
    ctx.strokeStyle = color + "66";
    ctx.lineWidth = 1;
    ctx.beginPath();
    let drawn = 0;
    for (let j = e - 1; j >= st && r.t[j] >= tStart; j--) {
      let w = 0;
      for (let k = 0; k < K; k++) w += g.shapes[k][N - 1] * r.q[k][j];
      const x = cx + R * Math.cos(r.psi[j]) * s,
        y = sideY - w * s;
      if (drawn === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
      drawn++;
    }
    ctx.stroke();
    return drawn;
  }

  // ---------------------------------------------------------------- status line
  function drawStatus() {
    if (!state.statusDirty) return;
    state.statusDirty = false;
    const s = state.status;
    const el = document.getElementById("connection");
    setText("connection", state.connection);
    const cls = "state-" + state.connection.split(" ")[0];
    if (el.className !== cls) el.className = cls;
    const speed = state.rotor ? state.rotor.rotor_speed_hz : s ? s.rotor_speed_hz : undefined;
    setText("rotor-speed", typeof speed === "number" ? speed.toFixed(3) : "–");
    setText("rotor-rpm", typeof speed === "number" ? "(" + (speed * 60).toFixed(1) + " rpm)" : "");
    if (!s) return;
    setText("scans-received", fmtInt(s.scans_received));
    setText("scans-lost", fmtInt(s.scans_lost));
    setText("scans-malformed", fmtInt(s.scans_malformed));
    setText("scans-other", fmtInt(s.scans_late) + " · " + fmtInt(s.scans_duplicate) + " · " + fmtInt(s.estimator_resets));
    const p99 = s.latency_us && s.latency_us.p99;
    setText("latency-p99", typeof p99 === "number" ? p99.toFixed(1) : "–");
    const parts = [];
    if (state.server && state.server.name) parts.push(state.server.name + (s.version ? " " + s.version : ""));
    if (s.input) parts.push("input " + s.input);
    if (s.method) parts.push("method " + s.method);
    if (typeof s.blades === "number") parts.push(s.blades + " blades × " + s.modes + " modes, " + s.sensors + " sensors");
    if (typeof s.ws_frames_dropped === "number") parts.push("ws frames dropped " + s.ws_frames_dropped);
    if (s.recording) parts.push("recording " + (s.recording.file || s.recording.dir) + " (" + s.recording.rows + " rows)");
    setText("source", parts.join(" · "));
  }

  // ---------------------------------------------------------------- the frame loop
  const fps = { frames: 0, since: performance.now(), workMax: 0 };

  function frame(now) {
    const t0 = performance.now();
    drawStatus();
    if (DRAW.has("flap")) drawFlaps(now);
    if (DRAW.has("harm")) drawHarmonics();
    if (DRAW.has("disk")) drawDisk(now / 1000);
    const work = performance.now() - t0;
    fps.frames++;
    fps.workMax = Math.max(fps.workMax, work);
    if (now - fps.since >= 1000) {
      const f = (fps.frames * 1000) / (now - fps.since);
      document.body.setAttribute("data-fps", f.toFixed(1));
      document.body.setAttribute("data-frame-work-ms", fps.workMax.toFixed(2));
      document.body.setAttribute("data-chart-hz", adaptChartRate(f).toFixed(1));
      setText("fps", f.toFixed(0));
      fps.frames = 0;
      fps.since = now;
      fps.workMax = 0;
    }
    requestAnimationFrame(frame);
  }

  // sizes are read only on a resize (debounced), never inside a frame
  let resizeTimer = 0;
  window.addEventListener("resize", () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => {
      const w = chartWidth(flapsEl);
      for (const bl of state.blades.values()) {
        if (bl.chart) bl.chart.setSize({ width: w, height: 150 });
        if (bl.harmChart) bl.harmChart.setSize({ width: harmWidth(), height: 130 });
      }
      disk.dirtyLayout = true;
    }, 150);
  });

  setText("flap-caption", "last " + WINDOW_S + " s, time axis in s before the newest sample");
  connect();
  requestAnimationFrame(frame);
})();
