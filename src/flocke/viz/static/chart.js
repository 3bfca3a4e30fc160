// flocke's canvas charts: line panels (with falls and resets marked), timelines, spike rasters.
// Each drawing sets canvas.dataset.points to the number of data points it drew.
"use strict";
(function () {
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#d62728"];
  const FALL = "#d62728", RESET = "#ff7f0e";
  const PAD = { l: 56, r: 22, t: 22, b: 22 };

  function setup(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(50, canvas.clientWidth), h = Math.max(30, canvas.clientHeight);
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
    }
    const ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    ctx.font = "11px system-ui, sans-serif";
    return { ctx, w, h };
  }

  function niceStep(range, n) {
    const raw = range / Math.max(1, n);
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const f = raw / mag;
    return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
  }

  function ticks(lo, hi, n) {
    if (!(hi > lo)) return [lo];
    const step = niceStep(hi - lo, n);
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return out;
  }

  function fmt(v) {
    const a = Math.abs(v);
    if (a === 0) return "0";
    if (a >= 1e5 || a < 1e-3) return v.toExponential(1);
    if (a >= 100) return v.toFixed(0);
    return String(+v.toPrecision(3));
  }

  function frame(ctx, w, h, x0, x1, y0, y1, title, ylabel) {
    const sx = (x) => PAD.l + ((x - x0) / (x1 - x0 || 1)) * (w - PAD.l - PAD.r);
    const sy = (y) => h - PAD.b - ((y - y0) / (y1 - y0 || 1)) * (h - PAD.t - PAD.b);
    ctx.strokeStyle = "#e3e7eb";
    ctx.fillStyle = "#66707c";
    ctx.lineWidth = 1;
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    for (const v of ticks(y0, y1, Math.max(2, Math.floor((h - PAD.t - PAD.b) / 35)))) {
      const y = Math.round(sy(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(PAD.l, y); ctx.lineTo(w - PAD.r, y); ctx.stroke();
      ctx.fillText(fmt(v), PAD.l - 4, y);
    }
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    for (const v of ticks(x0, x1, Math.max(2, Math.floor((w - PAD.l - PAD.r) / 90)))) {
      const x = Math.round(sx(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(x, PAD.t); ctx.lineTo(x, h - PAD.b); ctx.stroke();
      ctx.fillText(fmt(v), x, h - PAD.b + 3);
    }
    ctx.strokeStyle = "#9aa4ae";
    ctx.strokeRect(PAD.l + 0.5, PAD.t + 0.5, w - PAD.l - PAD.r, h - PAD.t - PAD.b);
    ctx.fillStyle = "#1d2733";
    ctx.textAlign = "left";
    ctx.textBaseline = "alphabetic";
    ctx.font = "600 12px system-ui, sans-serif";
    ctx.fillText(title + (ylabel ? " (" + ylabel + ")" : ""), PAD.l, PAD.t - 7);
    ctx.font = "11px system-ui, sans-serif";
    return { sx, sy };
  }

  function legend(ctx, w, items) {
    let x = w - PAD.r - 4;
    ctx.textAlign = "right";
    ctx.textBaseline = "alphabetic";
    for (let k = items.length - 1; k >= 0; k--) {
      const it = items[k];
      ctx.fillStyle = "#1d2733";
      ctx.fillText(it.label, x, PAD.t - 7);
      x -= ctx.measureText(it.label).width + 4;
      ctx.fillStyle = it.color;
      ctx.fillRect(x - 10, PAD.t - 15, 10, 8);
      x -= 22;
    }
  }

  function extent(lines, key, extra) {
    let lo = Infinity, hi = -Infinity;
    for (const ln of lines) for (const v of ln[key]) if (v !== null && isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
    for (const v of extra || []) if (isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
    if (!isFinite(lo)) return [0, 1];
    if (hi === lo) return lo === 0 ? [-0.5, 0.5] : [lo - Math.abs(lo) * 0.1, hi + Math.abs(hi) * 0.1];
    return [lo, hi];
  }

  // spec: {title, ylabel, lines: [{label, style, x, y}], falls, resets, xmax, hover: {x}}
  function line(canvas, spec) {
    const { ctx, w, h } = setup(canvas);
    const lines = spec.lines || [];
    let [x0, x1] = extent(lines, "x", spec.xmax ? [0, spec.xmax] : []);
    let [y0, y1] = extent(lines, "y");
    const pad = (y1 - y0) * 0.06;
    y0 -= pad; y1 += pad;
    const { sx, sy } = frame(ctx, w, h, x0, x1, y0, y1, spec.title || "", spec.ylabel || "");
    ctx.save();
    ctx.beginPath();
    ctx.rect(PAD.l, PAD.t, w - PAD.l - PAD.r, h - PAD.t - PAD.b);
    ctx.clip();
    const marks = [[spec.falls || [], FALL, [4, 3]], [spec.resets || [], RESET, [1, 3]]];
    for (const [steps, color, dash] of marks) {
      ctx.strokeStyle = color; ctx.setLineDash(dash); ctx.lineWidth = 1.2;
      for (const s of steps) { const x = Math.round(sx(s)) + 0.5; ctx.beginPath(); ctx.moveTo(x, PAD.t); ctx.lineTo(x, h - PAD.b); ctx.stroke(); }
    }
    ctx.setLineDash([]);
    let points = 0;
    const items = [];
    lines.forEach((ln, k) => {
      const color = PALETTE[k % PALETTE.length];
      ctx.strokeStyle = color;
      ctx.globalAlpha = ln.style === "faint" ? 0.35 : 1;
      ctx.lineWidth = ln.style === "faint" ? 0.8 : 1.6;
      ctx.beginPath();
      let pen = false, prevY = null;
      for (let i = 0; i < ln.x.length; i++) {
        const v = ln.y[i];
        if (v === null || !isFinite(v)) { pen = false; continue; }
        const X = sx(ln.x[i]), Y = sy(v);
        if (ln.style === "window") {  // the mean over the window (x[i-1], x[i]]
          const X0 = sx(i > 0 ? ln.x[i - 1] : 0);
          if (!pen) ctx.moveTo(X0, Y); else ctx.lineTo(X0, Y);
          ctx.lineTo(X, Y);
        } else if (ln.style === "step") {  // held from x[i] until the next sample
          if (!pen) ctx.moveTo(X, Y); else { ctx.lineTo(X, prevY); ctx.lineTo(X, Y); }
        } else if (!pen) ctx.moveTo(X, Y);
        else ctx.lineTo(X, Y);
        pen = true; prevY = Y; points++;
      }
      if (ln.style === "step" && pen && ln.x.length) ctx.lineTo(sx(Math.max(spec.xmax || 0, ln.x[ln.x.length - 1])), prevY);
      ctx.stroke();
      ctx.globalAlpha = 1;
      items.push({ label: ln.label, color });
    });
    if (spec.hover !== undefined && spec.hover !== null) hoverReadout(ctx, w, h, spec, sx, sy, x0, x1);
    ctx.restore();
    if ((spec.falls || []).length) items.push({ label: "fall", color: FALL });
    if ((spec.resets || []).length) items.push({ label: "reset", color: RESET });
    if (items.length > 1) legend(ctx, w, items);
    canvas.dataset.points = String(points);
    canvas.dataset.lines = String(lines.length);
    canvas._flocke = { spec, x0, x1 };
    return points;
  }

  function nearest(xs, x) {
    let lo = 0, hi = xs.length - 1;
    while (hi - lo > 1) { const m = (lo + hi) >> 1; if (xs[m] < x) lo = m; else hi = m; }
    return Math.abs(xs[lo] - x) <= Math.abs(xs[hi] - x) ? lo : hi;
  }

  function hoverReadout(ctx, w, h, spec, sx, sy, x0, x1) {
    const x = spec.hover;
    if (x < x0 || x > x1) return;
    const X = Math.round(sx(x)) + 0.5;
    ctx.strokeStyle = "#445"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X, PAD.t); ctx.lineTo(X, h - PAD.b); ctx.stroke();
    const parts = ["step " + Math.round(x)];
    spec.lines.forEach((ln, k) => {
      if (!ln.x.length) return;
      const i = nearest(ln.x, x), v = ln.y[i];
      if (v === null || !isFinite(v)) return;
      ctx.fillStyle = PALETTE[k % PALETTE.length];
      ctx.beginPath(); ctx.arc(sx(ln.x[i]), sy(v), 3, 0, 2 * Math.PI); ctx.fill();
      parts.push(ln.label + " " + fmt(v));
    });
    const text = parts.join("   ");
    const tw = ctx.measureText(text).width + 10;
    const bx = Math.min(Math.max(PAD.l + 2, X + 8), w - PAD.r - tw - 2);
    ctx.fillStyle = "rgba(255,255,255,0.92)"; ctx.fillRect(bx, PAD.t + 4, tw, 17);
    ctx.fillStyle = "#1d2733"; ctx.textAlign = "left"; ctx.textBaseline = "middle";
    ctx.fillText(text, bx + 5, PAD.t + 12.5);
  }

  function attachHover(canvas, redraw) {
    if (canvas._hoverAttached) return;
    canvas._hoverAttached = true;
    canvas.addEventListener("mousemove", (ev) => {
      const st = canvas._flocke;
      if (!st) return;
      const r = canvas.getBoundingClientRect();
      const px = ev.clientX - r.left;
      const x = st.x0 + ((px - PAD.l) / (r.width - PAD.l - PAD.r)) * (st.x1 - st.x0);
      redraw(x);
    });
    canvas.addEventListener("mouseleave", () => redraw(null));
  }

  // spec: {title, segments: [[start, end, label]], xmax}; colors: label -> color
  function timeline(canvas, spec, colors) {
    const { ctx, w, h } = setup(canvas);
    const segs = spec.segments || [];
    const x1 = Math.max(spec.xmax || 0, segs.length ? segs[segs.length - 1][1] : 1);
    const sx = (x) => PAD.l + (x / (x1 || 1)) * (w - PAD.l - PAD.r);
    const top = PAD.t, bot = h - 6;
    for (const [a, b, label] of segs) {
      ctx.fillStyle = colors[label] || "#999";
      ctx.fillRect(sx(a), top, Math.max(1, sx(b) - sx(a)), bot - top);
    }
    ctx.strokeStyle = "#9aa4ae";
    ctx.strokeRect(PAD.l + 0.5, top + 0.5, w - PAD.l - PAD.r, bot - top);
    ctx.fillStyle = "#1d2733";
    ctx.font = "600 12px system-ui, sans-serif";
    ctx.textAlign = "left"; ctx.textBaseline = "alphabetic";
    ctx.fillText(spec.title || "", PAD.l, PAD.t - 7);
    ctx.font = "11px system-ui, sans-serif";
    const labels = [...new Set(segs.map((s) => s[2]))];
    legend(ctx, w, labels.map((l) => ({ label: l, color: colors[l] || "#999" })));
    canvas.dataset.points = String(segs.length);
    return segs.length;
  }

  // data: {t: [s], i: [neuron], populations: [{name, start, stop, kind}], n_neurons, steps, dt}
  function raster(canvas, data) {
    const { ctx, w, h } = setup(canvas);
    const dur = data.steps * data.dt;
    const { sx, sy } = frame(ctx, w, h, 0, dur, -0.5, data.n_neurons - 0.5, "Spike raster — neuron index over s", "");
    const kind = new Array(data.n_neurons).fill("E");
    for (const p of data.populations) for (let n = p.start; n < p.stop; n++) kind[n] = p.kind;
    let points = 0;
    for (let k = 0; k < data.t.length; k++) {
      ctx.fillStyle = kind[data.i[k]] === "I" ? "#d62728" : "#1f77b4";
      ctx.fillRect(sx(data.t[k]) - 0.75, sy(data.i[k]) - 0.75, 1.5, 1.5);
      points++;
    }
    ctx.textAlign = "left"; ctx.textBaseline = "middle"; ctx.fillStyle = "#1d2733";
    for (const p of data.populations) {
      ctx.strokeStyle = "#c6cdd4";
      const y = sy(p.stop - 0.5);
      ctx.beginPath(); ctx.moveTo(PAD.l, y); ctx.lineTo(w - PAD.r, y); ctx.stroke();
    }
    legend(ctx, w, [{ label: "excitatory", color: "#1f77b4" }, { label: "inhibitory", color: "#d62728" }]);
    canvas.dataset.points = String(points);
    return points;
  }

  // star fill per outcome (found: white with a dark green edge, apart from the behavior colours)
  const SOURCE = { found: "#ffffff", lost: "#9aa4ae", current: "#ff7f0e", unknown: "#e0e0e0" };
  const FOUND_EDGE = "#1b5e20";

  function star(ctx, x, y, r) {
    ctx.beginPath();
    for (let k = 0; k < 10; k++) {
      const a = -Math.PI / 2 + (k * Math.PI) / 5, rr = k % 2 ? r * 0.45 : r;
      if (k) ctx.lineTo(x + rr * Math.cos(a), y + rr * Math.sin(a)); else ctx.moveTo(x + rr * Math.cos(a), y + rr * Math.sin(a));
    }
    ctx.closePath();
  }

  // data: /api/trajectory {x, y, b, labels, sources, found, falls, resets, extent}; colors: label -> color.
  // canvas._view = {z, cx, cy}: zoom factor over the fitted map and the centre (m); wheel, drag and double-click change it.
  function map(canvas, data, colors) {
    const { ctx, w, h } = setup(canvas);
    const LEG = 170;  // legend column on the right
    let [x0, x1, y0, y1] = data.extent;
    const pw = w - PAD.l - PAD.r - LEG, ph = h - PAD.t - PAD.b;
    const view = canvas._view || { z: 1, cx: null, cy: null };
    const scale = view.z * Math.min(pw / (x1 - x0 || 1), ph / (y1 - y0 || 1));  // equal metres per pixel on both axes
    const cx = view.cx === null ? (x0 + x1) / 2 : view.cx, cy = view.cy === null ? (y0 + y1) / 2 : view.cy;
    x0 = cx - pw / scale / 2; x1 = cx + pw / scale / 2; y0 = cy - ph / scale / 2; y1 = cy + ph / scale / 2;
    canvas._mapState = { data, colors, pw, ph, scale, cx, cy };
    attachMapControls(canvas);
    const { sx, sy } = frame(ctx, w - LEG, h, x0, x1, y0, y1, "Top-down path, coloured by behavior", "m");
    ctx.save();
    ctx.beginPath(); ctx.rect(PAD.l, PAD.t, pw, ph); ctx.clip();
    ctx.lineWidth = 3; ctx.lineJoin = "round";
    let points = 0;
    for (let i = 1; i < data.x.length; i++) {
      const lab = data.labels[data.b[i - 1]];
      ctx.strokeStyle = lab === undefined ? "#999" : (colors[lab] || "#999");
      ctx.beginPath(); ctx.moveTo(sx(data.x[i - 1]), sy(data.y[i - 1])); ctx.lineTo(sx(data.x[i]), sy(data.y[i])); ctx.stroke();
    }
    points = data.x.length;
    for (const s of data.sources) {
      star(ctx, sx(s.x), sy(s.y), s.outcome === "current" ? 8 : 6);
      ctx.fillStyle = SOURCE[s.outcome] || "#999"; ctx.fill();
      const found = s.outcome === "found";
      ctx.strokeStyle = found ? FOUND_EDGE : "#1d2733"; ctx.lineWidth = found ? 1.4 : 0.6; ctx.stroke();
    }
    for (const m of data.found) {
      ctx.beginPath(); ctx.arc(sx(m.x), sy(m.y), 2.5, 0, 2 * Math.PI);
      ctx.fillStyle = "#fff"; ctx.fill(); ctx.strokeStyle = "#1b5e20"; ctx.lineWidth = 1.4; ctx.stroke();
    }
    for (const m of data.resets) {
      const X = sx(m.x), Y = sy(m.y);
      ctx.beginPath(); ctx.moveTo(X, Y - 6); ctx.lineTo(X + 5, Y + 4); ctx.lineTo(X - 5, Y + 4); ctx.closePath();
      ctx.fillStyle = RESET; ctx.fill();
    }
    ctx.strokeStyle = FALL; ctx.lineWidth = 2.4;
    for (const m of data.falls) {
      const X = sx(m.x), Y = sy(m.y);
      ctx.beginPath(); ctx.moveTo(X - 5, Y - 5); ctx.lineTo(X + 5, Y + 5); ctx.moveTo(X + 5, Y - 5); ctx.lineTo(X - 5, Y + 5); ctx.stroke();
    }
    if (data.x.length) {
      ctx.fillStyle = "#1d2733";
      ctx.beginPath(); ctx.arc(sx(data.x[0]), sy(data.y[0]), 4, 0, 2 * Math.PI); ctx.fill();
      const n = data.x.length - 1;  // where the creature is now (the latest snapshot)
      ctx.beginPath(); ctx.arc(sx(data.x[n]), sy(data.y[n]), 6, 0, 2 * Math.PI);
      ctx.strokeStyle = "#1d2733"; ctx.lineWidth = 2; ctx.stroke();
    }
    ctx.restore();
    const count = (o) => data.sources.filter((s) => s.outcome === o).length;
    const items = data.labels.map((l) => ({ label: l, color: colors[l] || "#999", kind: "line" }));
    items.push({ label: "start", color: "#1d2733", kind: "dot" }, { label: "latest position", color: "#1d2733", kind: "ring" });
    for (const o of ["found", "lost", "current"]) if (count(o)) items.push({ label: "source " + o + " (" + count(o) + ")", color: SOURCE[o], kind: "star" });
    if (data.found.length) items.push({ label: "scent found here (" + data.found.length + ")", color: "#1b5e20", kind: "ring" });
    if (data.falls.length) items.push({ label: "fall (" + data.falls.length + ")", color: FALL, kind: "x" });
    if (data.resets.length) items.push({ label: "reset (" + data.resets.length + ")", color: RESET, kind: "dot" });
    ctx.textAlign = "left"; ctx.textBaseline = "middle";
    items.forEach((it, k) => {
      const X = w - LEG + 6, Y = PAD.t + 8 + k * 17;
      ctx.fillStyle = it.color; ctx.strokeStyle = it.color; ctx.lineWidth = 2;
      if (it.kind === "line") { ctx.beginPath(); ctx.moveTo(X, Y); ctx.lineTo(X + 16, Y); ctx.stroke(); }
      else if (it.kind === "star") { star(ctx, X + 8, Y, 6); ctx.fill(); ctx.strokeStyle = it.color === SOURCE.found ? FOUND_EDGE : "#1d2733"; ctx.lineWidth = 1; ctx.stroke(); }
      else if (it.kind === "ring") { ctx.beginPath(); ctx.arc(X + 8, Y, 4, 0, 2 * Math.PI); ctx.stroke(); }
      else if (it.kind === "x") { ctx.beginPath(); ctx.moveTo(X + 4, Y - 4); ctx.lineTo(X + 12, Y + 4); ctx.moveTo(X + 12, Y - 4); ctx.lineTo(X + 4, Y + 4); ctx.stroke(); }
      else { ctx.beginPath(); ctx.arc(X + 8, Y, 4, 0, 2 * Math.PI); ctx.fill(); }
      ctx.fillStyle = "#1d2733"; ctx.fillText(it.label, X + 22, Y);
    });
    canvas.dataset.points = String(points);
    canvas.dataset.sources = String(data.sources.length);
    canvas.dataset.found = String(data.found.length);
    canvas.dataset.falls = String(data.falls.length);
    canvas.dataset.zoom = String(view.z);
    return points;
  }

  function attachMapControls(canvas) {
    if (canvas._mapControls) return;
    canvas._mapControls = true;
    const redraw = () => { const st = canvas._mapState; map(canvas, st.data, st.colors); };
    const world = (ev) => {  // the map point under the pointer (m)
      const st = canvas._mapState, r = canvas.getBoundingClientRect();
      const px = ev.clientX - r.left - PAD.l - st.pw / 2, py = ev.clientY - r.top - PAD.t - st.ph / 2;
      return { px, py, x: st.cx + px / st.scale, y: st.cy - py / st.scale };
    };
    canvas.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const st = canvas._mapState, p = world(ev);
      const v = canvas._view || { z: 1 };
      const z = Math.min(500, Math.max(1, v.z * Math.exp(-ev.deltaY * 0.0015)));
      const s = st.scale * (z / v.z);  // keep the point under the pointer where it is
      canvas._view = { z, cx: p.x - p.px / s, cy: p.y + p.py / s };
      redraw();
    }, { passive: false });
    let drag = null;
    canvas.addEventListener("mousedown", (ev) => { drag = { x: ev.clientX, y: ev.clientY }; });
    window.addEventListener("mouseup", () => { drag = null; });
    canvas.addEventListener("mousemove", (ev) => {
      if (!drag || !canvas._mapState) return;
      const st = canvas._mapState;
      canvas._view = { z: (canvas._view || { z: 1 }).z, cx: st.cx - (ev.clientX - drag.x) / st.scale, cy: st.cy + (ev.clientY - drag.y) / st.scale };
      drag = { x: ev.clientX, y: ev.clientY };
      redraw();
    });
    canvas.addEventListener("dblclick", () => { canvas._view = null; redraw(); });
  }

  window.FlockeChart = { line, timeline, raster, map, attachHover, PALETTE };
})();
