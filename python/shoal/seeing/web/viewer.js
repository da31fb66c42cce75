// Shoal replay: draws a recorded run on a canvas. Vanilla JavaScript, no network access.
// The data (format "shoal-replay/1", documented in shoal/view.py) is embedded in the page as JSON.
// Lengths in m, times in s, speeds in m/s. AUVs and obstacles are numbered from 0, as in metrics.json,
// the trajectory and the figures (and the data-* attributes of #details).
(function () {
  "use strict";

  const $ = (id) => document.getElementById(id);

  function showError(error) {
    const p = document.createElement("p");
    p.id = "error";
    p.textContent = "The replay could not start: " + (error && error.message ? error.message : String(error));
    document.body.insertBefore(p, document.body.firstChild);
  }

  function decodeFloat32(b64, count, what) {
    const bin = atob(b64);
    if (bin.length !== count * 4) {
      throw new Error(what + ": expected " + count + " float32 values, got " + bin.length / 4);
    }
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Float32Array(bytes.buffer);
  }

  function fmt(x, digits) {
    return Number.isFinite(x) ? x.toFixed(digits) : "\u2014";
  }

  function niceStep(raw) {
    if (!(raw > 0) || !Number.isFinite(raw)) return 1;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    const m = raw / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  function tickLabel(v, step) {
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return (Math.abs(v) < step * 1e-6 ? 0 : v).toFixed(digits);
  }

  function main() {
    const DATA = JSON.parse($("shoal-data").textContent);
    if (DATA.format !== "shoal-replay/1") throw new Error("unknown data format " + DATA.format);
    const D = DATA.dim;
    const T = Float64Array.from(DATA.frames.t);
    const F = T.length;
    const N = DATA.agents.count;
    const IDS = DATA.agents.ids;
    const POS = decodeFloat32(DATA.positions.b64, F * N * D, "positions");
    const SPD = decodeFloat32(DATA.speed.b64, F * N, "speed");
    const T0 = T[0];
    const T1 = T[F - 1];
    const R = DATA.formation_range_m;
    const COLOURS = DATA.agents.colours;
    const DASHES = DATA.agents.dashes;  // per AUV, in line widths; a dashed AUV is drawn hollow
    const ONE_COLOUR = DATA.agents.colour;
    const STYLE = DATA.style;  // the scene's colours, those of the figures and animations
    for (const [name, colour] of Object.entries(STYLE)) {
      document.documentElement.style.setProperty("--" + name.replace(/_/g, "-"), colour);
    }
    document.documentElement.style.setProperty("--agent", COLOURS ? COLOURS[0] : ONE_COLOUR);
    const TARGET = DATA.target;
    const OBST = DATA.obstacles.map((o) => ({
      centre: o.centre,
      radius: o.radius,
      views: o.views || null, // outlines relative to the anchor, per view ("xy", "xz"); none: a circle
      track: o.track ? Float64Array.from([].concat(...o.track)) : null,
    }));
    // exact clearances, precomputed when some obstacle is not a circle (F, N), and the nearest obstacle
    const CLEAR = DATA.clearance ? decodeFloat32(DATA.clearance.b64, F * N, "clearance") : null;
    const NEAREST = DATA.clearance ? decodeFloat32(DATA.clearance.nearest_b64, F * N, "nearest") : null;
    const K = OBST.length;
    const moving = OBST.some((o) => o.track);
    // a survey's area and its coverage cells: the time each was first seen (s), -1 outside, -2 never seen
    const SURVEY = DATA.survey || null;
    const SEEN = SURVEY ? decodeFloat32(SURVEY.seen_b64, SURVEY.size[0] * SURVEY.size[1], "survey cells") : null;

    // trail AUVs: an even subset of those drawn
    const TRAIL_COUNT = Math.min(N, DATA.agents.trail_count);
    const TRAIL_IDX = new Int32Array(TRAIL_COUNT);
    for (let j = 0; j < TRAIL_COUNT; j++) TRAIL_IDX[j] = Math.floor((j * N) / TRAIL_COUNT);

    const state = {
      t: T0,
      playing: false,
      speed: DATA.playback.default_speed,
      trails: true,
      trailSeconds: DATA.playback.trail_s,
      edges: false,
      selected: -1,
      framesDrawn: 0,
      lastDrawMs: 0,
      maxDrawMs: 0,
      firstDrawAt: null,
      edgeCount: 0,
      frame: 0,
      ready: false,
    };

    // ---- the state at the current time: linear interpolation between the bracketing frames ----------
    const cur = new Float64Array(N * D);
    const curSpeed = new Float64Array(N);
    const obsCur = new Float64Array(K * D);

    function locate(t) {
      if (!(t > T0)) return { f: 0, a: 0 };
      if (t >= T1) return { f: F - 1, a: 0 };
      let lo = 0, hi = F - 1;
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (T[mid] <= t) lo = mid; else hi = mid;
      }
      const span = T[lo + 1] - T[lo];
      return { f: lo, a: span > 0 ? (t - T[lo]) / span : 0 };
    }

    function interpolate(buffer, offsetA, offsetB, count, a, out) {
      for (let k = 0; k < count; k++) {
        const x = buffer[offsetA + k];
        out[k] = a > 0 ? x + a * (buffer[offsetB + k] - x) : x;
      }
    }

    function updateCurrent() {
      const { f, a } = locate(state.t);
      state.frame = f;
      const g = Math.min(f + 1, F - 1);
      interpolate(POS, f * N * D, g * N * D, N * D, a, cur);
      interpolate(SPD, f * N, g * N, N, a, curSpeed);
      for (let k = 0; k < K; k++) {
        const o = OBST[k];
        for (let c = 0; c < D; c++) {
          if (o.track) {
            const x = o.track[f * D + c];
            obsCur[k * D + c] = a > 0 ? x + a * (o.track[g * D + c] - x) : x;
          } else {
            obsCur[k * D + c] = o.centre[c];
          }
        }
      }
    }

    function dist(i, j) {
      let s = 0;
      for (let c = 0; c < D; c++) {
        const d = cur[i * D + c] - cur[j * D + c];
        s += d * d;
      }
      return Math.sqrt(s);
    }

    function clearanceOf(i) {
      if (CLEAR) {
        const { f, a } = locate(state.t);
        const g = Math.min(f + 1, F - 1);
        const x = CLEAR[f * N + i];
        return { clearance: a > 0 ? x + a * (CLEAR[g * N + i] - x) : x, obstacle: NEAREST[f * N + i] };
      }
      let best = Infinity, which = -1;
      for (let k = 0; k < K; k++) {
        let s = 0;
        for (let c = 0; c < D; c++) {
          const d = cur[i * D + c] - obsCur[k * D + c];
          s += d * d;
        }
        const c = Math.sqrt(s) - OBST[k].radius;
        if (c < best) { best = c; which = k; }
      }
      return { clearance: best, obstacle: which };
    }

    function neighboursOf(i) {
      const out = [];
      if (!(R > 0)) return out;
      for (let j = 0; j < N; j++) {
        if (j === i) continue;
        const d = dist(i, j);
        if (d < R) out.push({ j, d });
      }
      out.sort((p, q) => p.d - q.d);
      return out;
    }

    // proximity graph: pairs within r, by a hashed cell list of side r
    let edges = new Int32Array(1024);
    function computeEdges() {
      state.edgeCount = 0;
      if (!(R > 0)) return;
      const inv = 1 / R, R2 = R * R, B = 131072, H = 65536;
      const cells = new Map();
      const keyOf = (cx, cy, cz) => ((cx + H) * B + (cy + H)) * B + (cz + H);
      const cellOf = new Float64Array(N * 3);
      for (let i = 0; i < N; i++) {
        let ok = true;
        for (let c = 0; c < D; c++) ok = ok && Number.isFinite(cur[i * D + c]);
        if (!ok) { cellOf[i * 3] = NaN; continue; }
        const cx = Math.floor(cur[i * D] * inv), cy = Math.floor(cur[i * D + 1] * inv);
        const cz = D === 3 ? Math.floor(cur[i * D + 2] * inv) : 0;
        cellOf[i * 3] = cx; cellOf[i * 3 + 1] = cy; cellOf[i * 3 + 2] = cz;
        const key = keyOf(cx, cy, cz);
        let list = cells.get(key);
        if (!list) { list = []; cells.set(key, list); }
        list.push(i);
      }
      let m = 0;
      const dz = D === 3 ? 1 : 0;
      for (let i = 0; i < N; i++) {
        const cx = cellOf[i * 3];
        if (Number.isNaN(cx)) continue;
        const cy = cellOf[i * 3 + 1], cz = cellOf[i * 3 + 2];
        for (let a = -1; a <= 1; a++) for (let b = -1; b <= 1; b++) for (let c = -dz; c <= dz; c++) {
          const list = cells.get(keyOf(cx + a, cy + b, cz + c));
          if (!list) continue;
          for (const j of list) {
            if (j <= i) continue;
            let s = 0;
            for (let e = 0; e < D; e++) {
              const d = cur[i * D + e] - cur[j * D + e];
              s += d * d;
            }
            if (s < R2) {
              if (2 * m + 2 > edges.length) {
                const grown = new Int32Array(edges.length * 2);
                grown.set(edges);
                edges = grown;
              }
              edges[2 * m] = i; edges[2 * m + 1] = j; m++;
            }
          }
        }
      }
      state.edgeCount = m;
    }

    // ---- a view of two axes (x-y, or x-z for the depth view of a 3-D run) ----------------------------
    const agentRadius = N <= 50 ? 4.5 : N <= 500 ? 3 : N <= 2000 ? 2.2 : 1.4;

    function View(parent, ax, ay, title) {
      const box = document.createElement("div");
      box.className = "view";
      const canvas = document.createElement("canvas");
      canvas.id = ay === 1 ? "view-top" : "view-depth";
      canvas.setAttribute("aria-label", title);
      box.appendChild(canvas);
      parent.appendChild(box);
      this.canvas = canvas;
      this.ctx = canvas.getContext("2d");
      this.ax = ax; this.ay = ay; this.title = title;
      this.w = 1; this.h = 1; this.scale = 1; this.cx = 0; this.cy = 0; this.userMoved = false;
      this.axisNames = ["x (m)", "y (m)", "z (m)"];
    }

    // The strips round a view that hold its title and tick labels (px): the data never lies under them.
    const GUTTER = { left: 48, right: 12, top: 24, bottom: 24 };
    const TICK_FONT = "12px system-ui, 'Liberation Sans', sans-serif";
    const TICK_INK = "#2f3a47";

    View.prototype.resize = function () {
      const r = this.canvas.getBoundingClientRect();
      const dpr = window.devicePixelRatio || 1;
      this.w = Math.max(1, r.width); this.h = Math.max(1, r.height);
      this.canvas.width = Math.round(this.w * dpr);
      this.canvas.height = Math.round(this.h * dpr);
      this.ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      // the centre of the area inside the gutters
      this.ox = GUTTER.left + Math.max(1, this.w - GUTTER.left - GUTTER.right) / 2;
      this.oy = GUTTER.top + Math.max(1, this.h - GUTTER.top - GUTTER.bottom) / 2;
      if (!this.userMoved) this.fit();
    };

    // The extent carries its margin already (the figures' margin), so it fills the area inside the gutters.
    View.prototype.fit = function () {
      const ex = DATA.extent[this.ax], ey = DATA.extent[this.ay];
      const sx = Math.max(ex[1] - ex[0], 1e-9), sy = Math.max(ey[1] - ey[0], 1e-9);
      const iw = Math.max(1, this.w - GUTTER.left - GUTTER.right), ih = Math.max(1, this.h - GUTTER.top - GUTTER.bottom);
      this.scale = Math.min(iw / sx, ih / sy);
      this.cx = (ex[0] + ex[1]) / 2; this.cy = (ey[0] + ey[1]) / 2;
      this.userMoved = false;
    };

    View.prototype.sx = function (x) { return this.ox + (x - this.cx) * this.scale; };
    View.prototype.sy = function (y) { return this.oy - (y - this.cy) * this.scale; };
    View.prototype.toWorld = function (px, py) {
      return [this.cx + (px - this.ox) / this.scale, this.cy - (py - this.oy) / this.scale];
    };

    View.prototype.ticks = function () {
      const step = niceStep(90 / this.scale);
      const [x0, y1] = this.toWorld(GUTTER.left, GUTTER.top);
      const [x1, y0] = this.toWorld(this.w - GUTTER.right, this.h - GUTTER.bottom);
      const xs = [], ys = [];
      for (let x = Math.ceil(x0 / step - 1e-9) * step; x <= x1 + step * 1e-9; x += step) xs.push(x);
      for (let y = Math.ceil(y0 / step - 1e-9) * step; y <= y1 + step * 1e-9; y += step) ys.push(y);
      return { step, xs, ys };
    };

    View.prototype.drawGrid = function () {
      const ctx = this.ctx;
      const { xs, ys } = this.ticks();
      ctx.lineWidth = 1;
      ctx.strokeStyle = "#e6eaef";
      ctx.beginPath();
      for (const x of xs) {
        const px = Math.round(this.sx(x)) + 0.5;
        ctx.moveTo(px, GUTTER.top); ctx.lineTo(px, this.h - GUTTER.bottom);
      }
      for (const y of ys) {
        const py = Math.round(this.sy(y)) + 0.5;
        ctx.moveTo(GUTTER.left, py); ctx.lineTo(this.w - GUTTER.right, py);
      }
      ctx.stroke();
    };

    // The axes over the scene: gutters, a frame, every tick in view labelled, the axis names, a scale bar.
    View.prototype.drawAxes = function () {
      const ctx = this.ctx;
      const { step, xs, ys } = this.ticks();
      const L = GUTTER.left, B = this.h - GUTTER.bottom, Rt = this.w - GUTTER.right;
      ctx.fillStyle = "#ffffff";
      ctx.fillRect(0, 0, this.w, GUTTER.top); ctx.fillRect(0, B, this.w, GUTTER.bottom);
      ctx.fillRect(0, 0, L, this.h); ctx.fillRect(Rt, 0, GUTTER.right, this.h);
      ctx.strokeStyle = "#9aa5b1"; ctx.lineWidth = 1;
      ctx.strokeRect(L + 0.5, GUTTER.top + 0.5, Rt - L - 1, B - GUTTER.top - 1);
      ctx.fillStyle = TICK_INK; ctx.font = TICK_FONT;
      ctx.textBaseline = "top"; ctx.textAlign = "center";
      ctx.beginPath();
      for (const x of xs) {
        const px = Math.round(this.sx(x)) + 0.5;
        ctx.moveTo(px, B); ctx.lineTo(px, B + 4);
        ctx.fillText(tickLabel(x, step), px, B + 6);
      }
      ctx.textBaseline = "middle"; ctx.textAlign = "right";
      for (const y of ys) {
        const py = Math.round(this.sy(y)) + 0.5;
        ctx.moveTo(L - 4, py); ctx.lineTo(L, py);
        ctx.fillText(tickLabel(y, step), L - 6, py);
      }
      ctx.strokeStyle = TICK_INK; ctx.stroke();
      ctx.font = "600 " + TICK_FONT;
      ctx.textAlign = "right"; ctx.textBaseline = "bottom";
      ctx.fillText(this.axisNames[this.ax] + " \u2192", Rt - 4, B - 4);
      ctx.textAlign = "left"; ctx.textBaseline = "top";
      ctx.fillText("\u2191 " + this.axisNames[this.ay], L + 4, GUTTER.top + 4);
      // scale bar
      const bar = niceStep(120 / this.scale);
      const len = bar * this.scale;
      ctx.strokeStyle = "#1d2733"; ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(Rt - 8 - len, B - 26); ctx.lineTo(Rt - 8, B - 26);
      ctx.stroke();
      ctx.fillStyle = "#1d2733"; ctx.font = TICK_FONT; ctx.textAlign = "right"; ctx.textBaseline = "bottom";
      ctx.fillText(tickLabel(bar, bar) + " m", Rt - 8, B - 29);
    };

    View.prototype.circle = function (x, y, r) {
      this.ctx.arc(this.sx(x), this.sy(y), Math.max(r * this.scale, 0.5), 0, 2 * Math.PI);
    };

    // the survey's cells seen by time t in the swath's colour, those not seen yet faintly in the gaps' colour
    const swathImage = SURVEY ? { canvas: document.createElement("canvas"), t: NaN } : null;
    function swathAt(t) {
      const [nx, ny] = SURVEY.size;
      if (swathImage.t === t) return swathImage.canvas;
      const c = swathImage.canvas;
      c.width = nx; c.height = ny;
      const g = c.getContext("2d"), img = g.createImageData(nx, ny);
      const hex = (h) => [1, 3, 5].map((k) => parseInt(h.slice(k, k + 2), 16));
      const seen = hex(STYLE.swath), gap = hex(STYLE.gap);
      for (let j = 0; j < ny; j++) {
        for (let i = 0; i < nx; i++) {
          const v = SEEN[j * nx + i];
          if (v === -1) continue;
          const o = 4 * ((ny - 1 - j) * nx + i);  // the image's first row is the grid's top
          const [r, gr, b] = v >= 0 && v <= t ? seen : gap;
          img.data[o] = r; img.data[o + 1] = gr; img.data[o + 2] = b;
          img.data[o + 3] = v >= 0 && v <= t ? 102 : 56;
        }
      }
      g.putImageData(img, 0, 0);
      swathImage.t = t;
      return c;
    }
    function coveredAt(t) {  // m², as the page draws it
      let n = 0;
      for (let k = 0; k < SEEN.length; k++) if (SEEN[k] >= 0 && SEEN[k] <= t) n++;
      return n * SURVEY.resolution * SURVEY.resolution;
    }

    View.prototype.drawScene = function () {
      const ctx = this.ctx, ax = this.ax, ay = this.ay;
      if (SURVEY && ax === 0 && ay === 1) {
        const [nx, ny] = SURVEY.size, r = SURVEY.resolution, [x0, y0] = SURVEY.origin;
        ctx.imageSmoothingEnabled = false;
        ctx.drawImage(swathAt(state.t), this.sx(x0), this.sy(y0 + ny * r), nx * r * this.scale, ny * r * this.scale);
        ctx.beginPath();
        SURVEY.polygon.forEach(([x, y], k) => { if (k === 0) ctx.moveTo(this.sx(x), this.sy(y)); else ctx.lineTo(this.sx(x), this.sy(y)); });
        ctx.closePath();
        ctx.strokeStyle = STYLE.survey_edge; ctx.lineWidth = 1.2; ctx.stroke();
      }
      // safe area, to scale
      if (TARGET && TARGET.safe_radius > 0) {
        ctx.beginPath();
        this.circle(TARGET.position[ax], TARGET.position[ay], TARGET.safe_radius);
        ctx.globalAlpha = 0.12; ctx.fillStyle = STYLE.target; ctx.fill(); ctx.globalAlpha = 1;
        ctx.setLineDash([6, 4]); ctx.strokeStyle = "#333"; ctx.lineWidth = 1.2; ctx.stroke();
        ctx.setLineDash([]);
      }
      // the way the guidance planned, dashed
      if (DATA.planned_path && DATA.planned_path.length > 1) {
        ctx.beginPath();
        DATA.planned_path.forEach((p, k) => {
          const x = this.sx(p[ax]), y = this.sy(p[ay]);
          if (k === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
        });
        // a broad pale band in the target's colour, under the trails (as in the figures)
        ctx.globalAlpha = 0.45; ctx.strokeStyle = STYLE.path; ctx.lineWidth = 6; ctx.lineJoin = "round";
        ctx.lineCap = "round"; ctx.stroke(); ctx.globalAlpha = 1;
      }
      // tracks of moving obstacles, faint
      if (moving) {
        ctx.strokeStyle = "rgba(90, 96, 105, 0.35)"; ctx.lineWidth = 1; ctx.setLineDash([3, 3]);
        for (const o of OBST) {
          if (!o.track) continue;
          ctx.beginPath();
          for (let f = 0; f < F; f++) {
            const x = this.sx(o.track[f * D + ax]), y = this.sy(o.track[f * D + ay]);
            if (f === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
          }
          ctx.stroke();
        }
        ctx.setLineDash([]);
      }
      // obstacles, to scale, where they are now: a circle, or the parts of their outline in this view
      const viewName = "xyz"[ax] + "xyz"[ay];
      for (let k = 0; k < K; k++) {
        const ox = obsCur[k * D + ax], oy = obsCur[k * D + ay];
        const parts = OBST[k].views ? OBST[k].views[viewName] || [] : [{ circle: [0, 0, OBST[k].radius] }];
        for (const part of parts) {
          ctx.fillStyle = STYLE.obstacle_face; ctx.strokeStyle = STYLE.obstacle_edge; ctx.lineWidth = 1;
          ctx.beginPath();
          if (part.circle) {
            this.circle(ox + part.circle[0], oy + part.circle[1], part.circle[2]);
          } else if (part.polygon) {
            part.polygon.forEach(([u, v], j) => {
              const x = this.sx(ox + u), y = this.sy(oy + v);
              if (j === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
            });
            ctx.closePath();
          } else if (part.band) { // the seabed (water above) or the surface (water below), seen from the side
            const [z, up] = part.band;
            const y = this.sy(z);
            const far = up > 0 ? this.h + 10 : -10;
            ctx.rect(-10, Math.min(y, far), this.w + 20, Math.abs(far - y));
            ctx.fillStyle = up > 0 ? STYLE.seabed : STYLE.surface;
          }
          ctx.fill(); ctx.stroke();
        }
      }
      if (K <= 30) {
        ctx.fillStyle = "#3b4048"; ctx.font = "10px system-ui, 'Liberation Sans', sans-serif";
        ctx.textAlign = "center"; ctx.textBaseline = "middle";
        for (let k = 0; k < K; k++) {
          const rpx = OBST[k].radius * this.scale;
          const seen = !OBST[k].views || (OBST[k].views[viewName] || []).some((p) => !p.band);
          if (rpx >= 9 && seen) ctx.fillText(String(k), this.sx(obsCur[k * D + ax]), this.sy(obsCur[k * D + ay]));
        }
      }
    };

    View.prototype.drawTrails = function () {
      if (!state.trails || !(state.trailSeconds > 0) || TRAIL_COUNT === 0) return;
      const ctx = this.ctx, ax = this.ax, ay = this.ay;
      const start = locate(state.t - state.trailSeconds).f;
      const end = state.frame;
      // sample frames start..end (at most ~64 points), then the interpolated current position
      const stride = Math.max(1, Math.ceil((end - start + 1) / 64));
      const frames = [];
      for (let f = start; f <= end; f += stride) frames.push(f);
      if (frames[frames.length - 1] !== end) frames.push(end);
      frames.push(-1);
      if (frames.length < 2) return;
      const chunks = Math.min(6, frames.length - 1);
      const px = (i, f, c) => (f < 0 ? cur[i * D + c] : POS[(f * N + i) * D + c]);
      ctx.lineWidth = N <= 50 ? 1.6 : N <= 500 ? 1.1 : 0.8;
      ctx.lineJoin = "round"; ctx.lineCap = "round";
      for (let b = 0; b < chunks; b++) {
        const lo = Math.floor((b * (frames.length - 1)) / chunks);
        const hi = Math.floor(((b + 1) * (frames.length - 1)) / chunks);
        ctx.globalAlpha = 0.1 + (0.75 * (b + 1)) / chunks;
        const strokeAgents = (list) => {
          for (const i of list) {
            let pen = false;
            for (let s = lo; s <= hi; s++) {
              const x = px(i, frames[s], ax), y = px(i, frames[s], ay);
              if (!Number.isFinite(x) || !Number.isFinite(y)) { pen = false; continue; }
              if (pen) ctx.lineTo(this.sx(x), this.sy(y)); else ctx.moveTo(this.sx(x), this.sy(y));
              pen = true;
            }
          }
        };
        if (COLOURS) {
          for (const i of TRAIL_IDX) {
            ctx.strokeStyle = COLOURS[i];
            ctx.setLineDash(DASHES[i].map((d) => d * ctx.lineWidth));
            ctx.beginPath(); strokeAgents([i]); ctx.stroke();
          }
          ctx.setLineDash([]);
        } else {
          ctx.strokeStyle = ONE_COLOUR;
          ctx.beginPath(); strokeAgents(TRAIL_IDX); ctx.stroke();
        }
      }
      ctx.globalAlpha = 1;
    };

    View.prototype.drawEdges = function () {
      if (!state.edges || state.edgeCount === 0) return;
      const ctx = this.ctx, ax = this.ax, ay = this.ay;
      ctx.strokeStyle = "rgba(70, 84, 100, 0.8)"; ctx.lineWidth = N <= 500 ? 1.4 : 0.8;
      ctx.beginPath();
      for (let m = 0; m < state.edgeCount; m++) {
        const i = edges[2 * m], j = edges[2 * m + 1];
        ctx.moveTo(this.sx(cur[i * D + ax]), this.sy(cur[i * D + ay]));
        ctx.lineTo(this.sx(cur[j * D + ax]), this.sy(cur[j * D + ay]));
      }
      ctx.stroke();
    };

    View.prototype.drawTarget = function () {
      if (!TARGET) return;
      const ctx = this.ctx;
      const x = this.sx(TARGET.position[this.ax]), y = this.sy(TARGET.position[this.ay]);
      ctx.beginPath();
      for (let k = 0; k < 10; k++) {
        const r = k % 2 ? 4 : 9.5, a = -Math.PI / 2 + (k * Math.PI) / 5;
        ctx.lineTo(x + r * Math.cos(a), y + r * Math.sin(a));
      }
      ctx.closePath();
      ctx.fillStyle = STYLE.target; ctx.fill();
      ctx.strokeStyle = "#222"; ctx.lineWidth = 0.8; ctx.stroke();
    };

    View.prototype.drawAgents = function () {
      const ctx = this.ctx, ax = this.ax, ay = this.ay, r = agentRadius;
      if (COLOURS) {
        ctx.lineWidth = 0.8; ctx.strokeStyle = "rgba(0, 0, 0, 0.55)";
        for (let i = 0; i < N; i++) {
          const x = cur[i * D + ax], y = cur[i * D + ay];
          if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
          ctx.beginPath();
          ctx.arc(this.sx(x), this.sy(y), r, 0, 2 * Math.PI);
          if (DASHES[i].length) {  // beyond the palette: a hollow dot in the AUV's colour
            ctx.fillStyle = "#ffffff"; ctx.fill();
            ctx.strokeStyle = COLOURS[i]; ctx.lineWidth = 2; ctx.stroke();
            ctx.strokeStyle = "rgba(0, 0, 0, 0.55)"; ctx.lineWidth = 0.8;
          } else {
            ctx.fillStyle = COLOURS[i]; ctx.fill();
            if (N <= 50) ctx.stroke();
          }
        }
      } else {
        ctx.fillStyle = ONE_COLOUR;
        ctx.beginPath();
        for (let i = 0; i < N; i++) {
          const x = cur[i * D + ax], y = cur[i * D + ay];
          if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
          const sx = this.sx(x), sy = this.sy(y);
          if (sx < -4 || sy < -4 || sx > this.w + 4 || sy > this.h + 4) continue;
          if (r >= 2) { ctx.moveTo(sx + r, sy); ctx.arc(sx, sy, r, 0, 2 * Math.PI); }
          else ctx.rect(sx - r, sy - r, 2 * r, 2 * r);
        }
        ctx.fill();
      }
      const i = state.selected;
      if (i >= 0) {
        const sx = this.sx(cur[i * D + ax]), sy = this.sy(cur[i * D + ay]);
        if (R > 0) {
          ctx.strokeStyle = "rgba(11, 99, 197, 0.85)"; ctx.lineWidth = 1.5;
          ctx.beginPath();
          for (const { j } of selectedNeighbours) {
            ctx.moveTo(sx, sy);
            ctx.lineTo(this.sx(cur[j * D + ax]), this.sy(cur[j * D + ay]));
          }
          ctx.stroke();
          ctx.setLineDash([4, 4]); ctx.lineWidth = 1;
          ctx.beginPath(); ctx.arc(sx, sy, R * this.scale, 0, 2 * Math.PI); ctx.stroke();
          ctx.setLineDash([]);
        }
        ctx.strokeStyle = "#000"; ctx.lineWidth = 2;
        ctx.beginPath(); ctx.arc(sx, sy, Math.max(r, 3) + 4, 0, 2 * Math.PI); ctx.stroke();
      }
    };

    View.prototype.draw = function () {
      const ctx = this.ctx;
      ctx.fillStyle = "#ffffff";
      ctx.fillRect(0, 0, this.w, this.h);
      this.drawGrid();
      this.drawScene();
      this.drawTrails();
      this.drawEdges();
      this.drawTarget();
      this.drawAgents();
      this.drawAxes();
      ctx.fillStyle = "#1d2733"; ctx.font = "600 13px system-ui, 'Liberation Sans', sans-serif";
      ctx.textAlign = "left"; ctx.textBaseline = "middle";
      ctx.fillText(this.title + "   t = " + fmt(state.t, 2) + " s", GUTTER.left, GUTTER.top / 2);
    };

    View.prototype.pick = function (px, py) {
      let best = -1, bestD = Math.pow(Math.max(8, agentRadius + 5), 2);
      for (let i = 0; i < N; i++) {
        const dx = this.sx(cur[i * D + this.ax]) - px, dy = this.sy(cur[i * D + this.ay]) - py;
        const d = dx * dx + dy * dy;
        if (d <= bestD) { bestD = d; best = i; }
      }
      return best;
    };

    View.prototype.attach = function () {
      const c = this.canvas;
      let down = null;
      c.addEventListener("pointerdown", (e) => {
        down = { x: e.offsetX, y: e.offsetY, cx: this.cx, cy: this.cy, moved: false };
        c.setPointerCapture(e.pointerId);
      });
      c.addEventListener("pointermove", (e) => {
        if (!down) return;
        const dx = e.offsetX - down.x, dy = e.offsetY - down.y;
        if (!down.moved && dx * dx + dy * dy < 16) return;
        down.moved = true;
        c.classList.add("dragging");
        this.cx = down.cx - dx / this.scale; this.cy = down.cy + dy / this.scale;
        this.userMoved = true;
        requestRender();
      });
      const up = (e) => {
        if (!down) return;
        c.classList.remove("dragging");
        if (!down.moved && e.type === "pointerup") select(this.pick(e.offsetX, e.offsetY));
        down = null;
      };
      c.addEventListener("pointerup", up);
      c.addEventListener("pointercancel", up);
      c.addEventListener("wheel", (e) => {
        e.preventDefault();
        const factor = Math.exp(-e.deltaY * (e.deltaMode === 1 ? 0.05 : 0.0015));
        const [wx, wy] = this.toWorld(e.offsetX, e.offsetY);
        this.scale = Math.min(Math.max(this.scale * factor, 1e-6), 1e6);
        this.cx = wx - (e.offsetX - this.ox) / this.scale;
        this.cy = wy + (e.offsetY - this.oy) / this.scale;
        this.userMoved = true;
        requestRender();
      }, { passive: false });
    };

    // ---- the plot of minimum clearance and separation over time --------------------------------------
    const S = DATA.series || {};
    const ST = Float64Array.from(S.t || []);
    const toArray = (v) => Float64Array.from((v || []).map((x) => (x === null ? NaN : x)));
    const PANELS = [
      // clearance on a symmetric log axis, linear within 1 m of zero: the band near the obstacles reads
      // as clearly as the hundred metres of open water before them
      { key: "min_clearance_m", label: "min clearance to an obstacle surface (m, log beyond 1 m)",
        colour: STYLE.clearance, values: toArray(S.min_clearance_m), zero: true, symlog: 1 },
      { key: "min_separation_m", label: "min separation between AUVs (m)", colour: STYLE.separation,
        values: toArray(S.min_separation_m), zero: false, symlog: 0 },
      { key: "navigation_error_m", label: "mean navigation error of the AUVs (m)", colour: STYLE.navigation,
        values: toArray(S.navigation_error_m), zero: false, symlog: 0 },
      { key: "slot_error_rms_m", label: "RMS slot error of the formation (m)", colour: STYLE.slot_error,
        values: toArray(S.slot_error_rms_m), zero: true, symlog: 0 },
      { key: "coverage_percent", label: "survey area seen so far (%)", colour: STYLE.swath, unit: "%",
        values: toArray(S.coverage_percent), zero: true, symlog: 0 },
    ].filter((p) => p.values.length === ST.length && p.values.some(Number.isFinite));
    if (PANELS.length > 3) $("plot").style.height = 76 * PANELS.length + "px";  // room for each panel

    function Plot(canvas) {
      this.canvas = canvas; this.ctx = canvas.getContext("2d"); this.w = 1; this.h = 1;
      this.left = 58; this.right = 14; this.top = 8; this.bottom = 26;
    }
    Plot.prototype.resize = View.prototype.resize;
    Plot.prototype.fit = function () {};
    Plot.prototype.tx = function (t) {
      return this.left + ((t - T0) / Math.max(T1 - T0, 1e-12)) * (this.w - this.left - this.right);
    };
    Plot.prototype.timeAt = function (px) {
      return T0 + ((px - this.left) / Math.max(this.w - this.left - this.right, 1)) * (T1 - T0);
    };
    Plot.prototype.valueAt = function (values, t) {
      if (ST.length === 0) return NaN;
      let lo = 0, hi = ST.length - 1;
      if (t >= ST[hi]) return values[hi];
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (ST[mid] <= t) lo = mid; else hi = mid;
      }
      return values[lo];
    };
    Plot.prototype.draw = function () {
      const ctx = this.ctx, w = this.w, h = this.h;
      ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, w, h);
      ctx.font = TICK_FONT;
      if (PANELS.length === 0) {
        ctx.fillStyle = "#5b6775"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
        ctx.fillText("this run has no clearance or separation series", w / 2, h / 2);
        return;
      }
      const label = 16;  // a strip above each panel for its label
      const panelH = (h - this.top - this.bottom - 8 * (PANELS.length - 1)) / PANELS.length - label;
      const x0 = this.left, x1 = w - this.right;
      PANELS.forEach((p, n) => {
        const y0 = this.top + label + n * (panelH + label + 8), y1 = y0 + panelH;
        // f maps a value to the axis: linear, or a symmetric log with a linear band of p.symlog m round zero
        const c = p.symlog;
        const f = c > 0 ? (v) => Math.sign(v) * Math.log10(1 + Math.abs(v) / c) : (v) => v;
        let lo = Infinity, hi = -Infinity;
        for (const v of p.values) if (Number.isFinite(v)) { lo = Math.min(lo, f(v)); hi = Math.max(hi, f(v)); }
        if (p.zero) { lo = Math.min(lo, 0); hi = Math.max(hi, 0); }
        const pad = Math.max((hi - lo) * 0.08, 1e-6);
        lo -= pad; hi += pad;
        const ty = (v) => y1 - ((f(v) - lo) / (hi - lo)) * (y1 - y0);
        ctx.strokeStyle = "#d8dee6"; ctx.lineWidth = 1;
        ctx.strokeRect(x0 + 0.5, y0 + 0.5, x1 - x0, y1 - y0);
        let ticks = [], step = 1;
        if (c > 0) {  // 0, ±1, 2, 5 × 10^k, kept where they are at least 14 px apart
          const marks = [0];
          for (let k = 0; k < 7; k++) for (const m of [1, 2, 5]) { const v = m * Math.pow(10, k) * c; marks.push(v, -v); }
          marks.sort((a, b) => a - b);
          let last = -Infinity;
          for (const v of marks) {
            if (f(v) < lo || f(v) > hi) continue;
            const y = ty(v);
            if (Math.abs(y - last) >= 14 || v === 0) { ticks.push(v); last = y; }
          }
        } else {
          step = niceStep((hi - lo) / Math.max(2, panelH / 28));
          for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) ticks.push(v);
        }
        ctx.fillStyle = TICK_INK; ctx.textAlign = "right"; ctx.textBaseline = "middle";
        ctx.font = TICK_FONT;
        ctx.strokeStyle = "#eef1f4";
        ctx.beginPath();
        for (const v of ticks) {
          ctx.moveTo(x0, Math.round(ty(v)) + 0.5); ctx.lineTo(x1, Math.round(ty(v)) + 0.5);
          ctx.fillText(c > 0 ? String(v) : tickLabel(v, step), x0 - 4, ty(v));
        }
        ctx.stroke();
        if (p.zero) {
          ctx.setLineDash([4, 3]); ctx.strokeStyle = p.colour; ctx.beginPath();
          ctx.moveTo(x0, ty(0)); ctx.lineTo(x1, ty(0)); ctx.stroke(); ctx.setLineDash([]);
        }
        ctx.save();
        ctx.beginPath(); ctx.rect(x0, y0, x1 - x0, y1 - y0); ctx.clip();
        ctx.strokeStyle = p.colour; ctx.lineWidth = 1.4; ctx.beginPath();
        let pen = false;
        for (let k = 0; k < ST.length; k++) {
          const v = p.values[k];
          if (!Number.isFinite(v)) { pen = false; continue; }
          if (pen) ctx.lineTo(this.tx(ST[k]), ty(v)); else ctx.moveTo(this.tx(ST[k]), ty(v));
          pen = true;
        }
        ctx.stroke();
        ctx.restore();
        const now = this.valueAt(p.values, state.t);
        ctx.fillStyle = p.colour; ctx.fillRect(x0, y0 - 11, 14, 3);
        ctx.fillStyle = "#1d2733"; ctx.textAlign = "left"; ctx.textBaseline = "bottom";
        ctx.fillText(p.label + ":  " + fmt(now, 2) + " " + (p.unit || "m") + " at the current time", x0 + 20, y0 - 3);
      });
      // time axis
      const tstep = niceStep((T1 - T0) / Math.max(2, (x1 - x0) / 80));
      ctx.fillStyle = TICK_INK; ctx.font = TICK_FONT; ctx.textAlign = "center"; ctx.textBaseline = "top";
      for (let t = Math.ceil(T0 / tstep) * tstep; t <= T1 + 1e-9; t += tstep) {
        ctx.fillText(tickLabel(t, tstep), this.tx(t), h - this.bottom + 4);
      }
      ctx.textAlign = "right";
      ctx.fillText("t (s)", x1, h - 12);
      // the current time
      const px = Math.round(this.tx(state.t)) + 0.5;
      ctx.strokeStyle = "#e4002b"; ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.moveTo(px, this.top); ctx.lineTo(px, h - this.bottom); ctx.stroke();
      this.markerX = px;
    };
    Plot.prototype.attach = function () {
      let down = false;
      const seekTo = (e) => seek(this.timeAt(e.offsetX));
      this.canvas.addEventListener("pointerdown", (e) => {
        down = true; this.canvas.setPointerCapture(e.pointerId); seekTo(e);
      });
      this.canvas.addEventListener("pointermove", (e) => { if (down) seekTo(e); });
      this.canvas.addEventListener("pointerup", () => { down = false; });
      this.canvas.addEventListener("pointercancel", () => { down = false; });
    };

    // ---- page: header, controls, details -------------------------------------------------------------
    const m = DATA.metrics || {};
    const nAll = DATA.agents.source_count;
    $("title").textContent = DATA.name + " \u2014 " + nAll.toLocaleString("en") + " AUV" + (nAll === 1 ? "" : "s") +
      (D === 3 ? " in 3-D" : "");
    $("subtitle").textContent = (DATA.description ? DATA.description + " " : "") +
      "Replay of " + fmt(T1 - T0, 1) + " s" + (K ? ", " + K + " obstacle" + (K === 1 ? "" : "s") + (moving ? " (moving)" : "") : "") +
      (R > 0 ? "; proximity range r = " + fmt(R, 2) + " m" : "") + ".";
    const parts = [];
    if (m.arrived !== undefined && m.arrived !== null) {
      parts.push(m.all_arrived ? "all arrived" + (Number.isFinite(m.last_arrival_s) ? ", the last at " + fmt(m.last_arrival_s, 1) + " s" : "")
        : m.arrived + " of " + (m.n_agents || nAll) + " arrived");
    }
    if (Number.isFinite(m.in_at_end) && m.all_in_at_end === false && m.arrived > m.in_at_end) {
      parts.push("only " + m.in_at_end + " of " + (m.n_agents || nAll) + " in at the end");
    }
    if (Number.isFinite(m.min_clearance_m)) {
      parts.push("min clearance " + fmt(m.min_clearance_m, 2) + " m (AUV " + m.min_clearance_auv + ", obstacle " +
        m.min_clearance_obstacle + ", t = " + fmt(m.min_clearance_time_s, 2) + " s)");
    }
    if (Number.isFinite(m.min_separation_m)) {
      const pair = m.min_separation_pair ? " (AUVs " + m.min_separation_pair[0] + " and " + m.min_separation_pair[1] + ")" : "";
      parts.push("min separation " + fmt(m.min_separation_m, 2) + " m" + pair);
    }
    if (Number.isFinite(m.collisions)) {
      const first = (m.collision_events || [])[0];
      const who = !first ? "" : first.kind === "auvs"
        ? " (first: AUVs " + (first.auvs[0] + 1) + " and " + (first.auvs[1] + 1) + ", t = " + fmt(first.t_s, 2) + " s)"
        : " (first: AUV " + (first.auv + 1) + " at obstacle " + (first.obstacle + 1) + ", t = " + fmt(first.t_s, 2) + " s)";
      parts.push(m.collisions === 0 ? "no collision (separation " + fmt(m.required_separation_m, 2) + " m, clearance " +
        fmt(m.required_clearance_m, 2) + " m kept)" : m.collisions.toLocaleString("en") + " collisions" + who);
    }
    if (m.success !== undefined && m.success !== null) parts.push(m.success ? "success" : "not a success");
    if (Number.isFinite(m.mean_order)) parts.push("mean order " + fmt(m.mean_order, 3));
    if (Number.isFinite(m.min_connectivity)) parts.push("min algebraic connectivity " + fmt(m.min_connectivity, 3));
    if (Number.isFinite(m.navigation_error_mean_m)) {
      parts.push("navigation error mean " + fmt(m.navigation_error_mean_m, 2) + " m, max " + fmt(m.navigation_error_max_m, 2) + " m");
    }
    if (Number.isFinite(m.coverage_fraction)) {
      parts.push("survey covered " + fmt(100 * m.coverage_fraction, 1) + " % (" + fmt(m.covered_m2, 0) + " of " +
        fmt(m.coverage_area_m2, 0) + " m\u00b2), " + m.gaps + " gap" + (m.gaps === 1 ? "" : "s") + " (" + fmt(m.gap_m2, 0) + " m\u00b2)");
    }
    if (Number.isFinite(m.slot_error_rms_m)) {
      parts.push("slot error RMS " + fmt(m.slot_error_rms_m, 2) + " m, max " + fmt(m.slot_error_max_m, 2) + " m");
    }
    $("summary").textContent = parts.length ? parts.join(" \u00b7 ") + "; measured at every integration step." : "";
    const note = $("decimation-note");
    if (DATA.decimation.note) { note.textContent = DATA.decimation.note; note.hidden = false; }
    $("footer").textContent = "Made with Shoal. Lengths in m, times in s, speeds in m/s. Embedded: " +
      F.toLocaleString("en") + " frames \u00d7 " + N.toLocaleString("en") + " AUVs. Obstacles and the safe area are drawn to scale.";

    const slider = $("time-slider");
    slider.min = String(T0); slider.max = String(T1); slider.value = String(T0);
    const speedSel = $("speed");
    for (const s of DATA.playback.speeds) {
      const o = document.createElement("option");
      o.value = String(s); o.textContent = s + "\u00d7";
      if (s === state.speed) o.selected = true;
      speedSel.appendChild(o);
    }
    const trailInput = $("trail-seconds");
    trailInput.value = String(state.trailSeconds);
    const edgesBox = $("edges");
    if (!(R > 0)) {
      edgesBox.disabled = true;
      $("edges-label").classList.add("disabled");
      $("edges-label").title = "the scenario has no formation term, so no proximity range r";
    } else {
      $("edges-label").title = "pairs of AUVs closer than r = " + fmt(R, 2) + " m";
    }

    const viewsEl = $("views");
    const views = [];
    if (D === 3) {
      viewsEl.classList.add("two");
      views.push(new View(viewsEl, 0, 1, "top view (x\u2013y)"));
      views.push(new View(viewsEl, 0, 2, "depth view (x\u2013z)"));
    } else {
      views.push(new View(viewsEl, 0, 1, "x\u2013y"));
    }
    const plot = new Plot($("plot"));

    let selectedNeighbours = [];
    const details = $("details");
    const detailsHint = details.innerHTML;

    function select(i) {
      state.selected = i;
      requestRender();
    }

    function updateDetails() {
      const i = state.selected;
      if (i < 0) {
        selectedNeighbours = [];
        if (details.dataset.agent !== undefined) {
          details.innerHTML = detailsHint;
          for (const k of Object.keys(details.dataset)) delete details.dataset[k];
        }
        return;
      }
      const id = IDS[i];
      const { clearance, obstacle } = clearanceOf(i);
      selectedNeighbours = neighboursOf(i);
      const pos = [];
      for (let c = 0; c < D; c++) pos.push(fmt(cur[i * D + c], 2));
      const arrival = DATA.agents.arrival_time_s[i];
      let toTarget = NaN;
      if (TARGET) {
        let s = 0;
        for (let c = 0; c < D; c++) { const d = cur[i * D + c] - TARGET.position[c]; s += d * d; }
        toTarget = Math.sqrt(s);
      }
      const rows = [
        ["time", fmt(state.t, 2) + " s"],
        ["position", "(" + pos.join(", ") + ") m"],
        ["speed", fmt(curSpeed[i], 3) + " m/s"],
        ["clearance", K ? fmt(clearance, 2) + " m to obstacle " + obstacle + "\u2019s surface" : "no obstacles"],
        ["to target", TARGET ? fmt(toTarget, 2) + " m (safe radius " + fmt(TARGET.safe_radius, 1) + " m)" : "\u2014"],
        ["arrival", arrival === null || arrival === undefined ? "never arrived" : fmt(arrival, 2) + " s" + (state.t >= arrival ? " (arrived)" : "")],
        ["neighbours", R > 0 ? selectedNeighbours.length + " within r = " + fmt(R, 2) + " m" +
          (selectedNeighbours.length ? ": " + selectedNeighbours.slice(0, 24).map((n) => "AUV " + IDS[n.j] + " (" + fmt(n.d, 1) + " m)").join(", ") +
            (selectedNeighbours.length > 24 ? ", \u2026" : "") : "") : "no formation range"],
      ];
      const h = document.createElement("h2");
      h.textContent = "AUV " + id;
      h.id = "details-title";
      const dl = document.createElement("dl");
      for (const [k, v] of rows) {
        const dt = document.createElement("dt"); dt.textContent = k;
        const dd = document.createElement("dd"); dd.textContent = v; dd.dataset.field = k.replace(" ", "-");
        dl.append(dt, dd);
      }
      details.replaceChildren(h, dl);
      details.dataset.agent = String(id);
      details.dataset.t = String(state.t);
      details.dataset.speed = String(curSpeed[i]);
      details.dataset.clearance = K ? String(clearance) : "";
      details.dataset.obstacle = K ? String(obstacle) : "";
      details.dataset.neighbours = selectedNeighbours.map((n) => IDS[n.j]).join(",");
    }

    function updateControls() {
      slider.value = String(state.t);
      $("time-readout").textContent = "t = " + fmt(state.t, 2) + " s of " + fmt(T1, 2) + " s";
      $("play").innerHTML = state.playing ? "&#10074;&#10074; Pause" : "&#9654; Play";
    }

    function render() {
      const start = performance.now();
      updateCurrent();
      if (state.edges) computeEdges(); else state.edgeCount = 0;
      updateDetails();
      for (const v of views) v.draw();
      plot.draw();
      updateControls();
      state.framesDrawn++;
      state.lastDrawMs = performance.now() - start;
      if (state.framesDrawn > 1) state.maxDrawMs = Math.max(state.maxDrawMs, state.lastDrawMs);
      if (state.firstDrawAt === null) state.firstDrawAt = performance.now();
    }

    let pending = false;
    function requestRender() {
      if (pending || state.playing) return;
      pending = true;
      requestAnimationFrame(() => { pending = false; render(); });
    }

    let lastTs = null;
    function tick(ts) {
      if (!state.playing) { lastTs = null; return; }
      if (lastTs !== null) {
        state.t = Math.min(T1, state.t + ((ts - lastTs) / 1000) * state.speed);
        if (state.t >= T1) state.playing = false;
      }
      lastTs = ts;
      render();
      if (state.playing) requestAnimationFrame(tick); else lastTs = null;
    }

    function play() {
      if (state.playing) return;
      if (state.t >= T1) state.t = T0;
      state.playing = true;
      lastTs = null;
      requestAnimationFrame(tick);
      updateControls();
    }
    function pause() { state.playing = false; requestRender(); }
    function seek(t) {
      state.t = Math.min(Math.max(Number(t), T0), T1);
      if (!state.playing) requestRender();
    }
    function stepFrame(delta) {
      const { f, a } = locate(state.t);
      const g = delta > 0 ? Math.min(F - 1, f + 1) : (a > 0 ? f : Math.max(0, f - 1));
      pause();
      seek(T[g]);
    }

    $("play").addEventListener("click", () => (state.playing ? pause() : play()));
    slider.addEventListener("input", () => seek(slider.value));
    speedSel.addEventListener("change", () => { state.speed = Number(speedSel.value); });
    $("legend-path").hidden = !(DATA.planned_path && DATA.planned_path.length > 1);
    $("legend-swath").hidden = $("legend-gap").hidden = !SURVEY;
    $("trails").addEventListener("change", (e) => { state.trails = e.target.checked; requestRender(); });
    trailInput.addEventListener("change", () => {
      const v = Number(trailInput.value);
      if (Number.isFinite(v) && v >= 0) state.trailSeconds = v; else trailInput.value = String(state.trailSeconds);
      requestRender();
    });
    edgesBox.addEventListener("change", () => { state.edges = edgesBox.checked; requestRender(); });
    $("fit").addEventListener("click", () => { for (const v of views) v.fit(); requestRender(); });
    document.addEventListener("keydown", (e) => {
      const tag = e.target && e.target.tagName;
      if (tag === "SELECT" || (tag === "INPUT" && e.target.type !== "checkbox") || e.ctrlKey || e.metaKey || e.altKey) return;
      if ((tag === "BUTTON" || tag === "INPUT") && (e.key === " " || e.key === "Enter")) return;  // their own click
      if (e.key === " ") { e.preventDefault(); state.playing ? pause() : play(); }
      else if (e.key === "ArrowRight") { e.preventDefault(); stepFrame(1); }
      else if (e.key === "ArrowLeft") { e.preventDefault(); stepFrame(-1); }
      else if (e.key === "Home") { e.preventDefault(); pause(); seek(T0); }
      else if (e.key === "End") { e.preventDefault(); pause(); seek(T1); }
    });

    for (const v of views) v.attach();
    plot.attach();
    const resizeAll = () => { for (const v of views) v.resize(); plot.resize(); };
    resizeAll();
    if (typeof ResizeObserver === "function") {
      const ro = new ResizeObserver(() => { resizeAll(); if (state.playing) return; render(); });
      for (const v of views) ro.observe(v.canvas);
      ro.observe(plot.canvas);
    } else {
      window.addEventListener("resize", () => { resizeAll(); requestRender(); });
    }
    render();
    state.ready = true;

    // For scripts and tests: the replay's state and a few controls.
    window.shoalReplay = {
      data: DATA, state, views, plot, play, pause, seek, render,
      edges: () => Array.from(edges.subarray(0, 2 * state.edgeCount)),
      toScreen: (view, x, y) => [views[view].sx(x), views[view].sy(y)],
      position: (i) => Array.from(cur.subarray(i * D, i * D + D)),
      drawnIndex: (id) => IDS.indexOf(id),
      coveredAt: (t) => (SURVEY ? coveredAt(t) : null),
    };
  }

  try {
    main();
  } catch (error) {
    showError(error);
    throw error;
  }
})();
