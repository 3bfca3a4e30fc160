// The flocke dashboard page: run and sweep lists, one run's charts, live polling.
"use strict";
(function () {
  const $ = (sel) => document.querySelector(sel);
  const LIST_POLL_MS = 5000;
  const state = {
    runs: [], sweeps: [], sort: { key: "name", dir: 1 }, filter: "", sweep: null,
    selected: null, detail: null, stamp: null, pollS: 2, timer: null, listTimer: null,
    colors: {}, spikeIndex: -1, listRendered: 0, detailRendered: 0, trajectory: null, trajectoryRendered: 0,
  };

  function num(v, digits) {
    if (v === null || v === undefined || v === "") return "–";
    if (typeof v !== "number") return String(v);
    return digits === undefined ? v.toLocaleString("en") : v.toFixed(digits);
  }

  function el(tag, attrs, text) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v; else if (k.startsWith("data-")) e.setAttribute(k, v); else e[k] = v;
    }
    if (text !== undefined) e.textContent = text;
    return e;
  }

  async function getJSON(url) {
    const r = await fetch(url, { cache: "no-store" });
    if (!r.ok) throw new Error(url + ": " + r.status);
    return r.json();
  }

  function setLive(ok) {
    const live = $("#live");
    live.classList.toggle("error", !ok);
    live.classList.remove("idle");
    setTimeout(() => live.classList.add("idle"), 400);
    $("#updated").textContent = ok ? "updated " + new Date().toLocaleTimeString() : "server unreachable";
  }

  // ------------------------------------------------------------------ lists
  async function loadList() {
    clearTimeout(state.listTimer);
    try {
      const d = await getJSON("/api/runs");
      state.runs = d.runs; state.sweeps = d.sweeps; state.pollS = d.poll_s || 2;
      $("#root").textContent = d.root;
      renderSweeps(); renderRuns();
      setLive(true);
      if (!state.listRendered++) {
        performance.mark("runs-rendered");
        document.body.dataset.state = "ready";
        route();
      }
    } catch (e) {
      setLive(false);
    }
    state.listTimer = setTimeout(loadList, LIST_POLL_MS);
  }

  function renderSweeps() {
    const sec = $("#sweeps-section"), body = $("#sweeps tbody");
    sec.hidden = state.sweeps.length === 0;
    body.replaceChildren();
    for (const s of state.sweeps) {
      const tr = el("tr", { "data-sweep-id": s.id });
      const res = s.results ? Object.entries(s.results).map(([k, v]) => k + ": " + v + " rows").join(", ") : "–";
      const dist = s.distance_mean === null ? "–" : num(s.distance_mean, 2) + (s.distance_sd === null ? "" : " ± " + num(s.distance_sd, 2));
      for (const [v, cls] of [[s.name], [num(s.runs), "num"], [num(s.done), "num"], [num(s.running), "num"], [dist, "num"], [res]])
        tr.append(el("td", { class: cls || "" }, v));
      tr.addEventListener("click", () => { state.sweep = state.sweep === s.id ? null : s.id; renderRuns(); });
      body.append(tr);
    }
  }

  function visibleRuns() {
    const f = state.filter.toLowerCase();
    let rows = state.runs.filter((r) => {
      if (state.sweep && r.sweep !== state.sweep && !(r.sweep || "").startsWith(state.sweep + "/")) return false;
      if (!f) return true;
      return [r.id, r.body, r.config, r.terrain, r.sweep, r.status].some((v) => String(v || "").toLowerCase().includes(f));
    });
    const { key, dir } = state.sort;
    rows.sort((a, b) => {
      const x = a[key], y = b[key];
      if (x === y) return a.id < b.id ? -1 : 1;
      if (x === null || x === undefined) return 1;
      if (y === null || y === undefined) return -1;
      return (x < y ? -1 : 1) * dir;
    });
    return rows;
  }

  function renderRuns() {
    const body = $("#runs tbody");
    const rows = visibleRuns();
    body.replaceChildren();
    for (const r of rows) {
      const tr = el("tr", { "data-run-id": r.id, class: r.id === state.selected ? "selected" : "" });
      const status = el("td");
      status.append(el("span", { class: "badge " + r.status }, r.status));
      let steps = num(r.steps);
      if (r.steps_total && r.status !== "done") steps += " / " + num(r.steps_total);
      const cells = [
        el("td", {}, r.name), el("td", {}, r.sweep || "–"), status, el("td", {}, r.body || "–"),
        el("td", {}, r.config || "–"), el("td", {}, r.terrain || "–"), el("td", { class: "num" }, num(r.seed)),
        el("td", { class: "num" }, steps), el("td", { class: "num" }, num(r.distance_m, 2)),
        el("td", { class: "num" }, num(r.falls)), el("td", { class: "num" }, num(r.upright_streak)),
        el("td", { class: "num" }, num(r.actor_competence, 3)), el("td", { class: "num" }, num(r.steps_per_s, 0)),
      ];
      tr.append(...cells);
      tr.addEventListener("click", () => { location.hash = "run=" + encodeURIComponent(r.id); });
      body.append(tr);
    }
    $("#runs").dataset.count = String(rows.length);
    $("#run-count").textContent = "(" + rows.length + (rows.length !== state.runs.length ? " of " + state.runs.length : "") + ")";
    $("#empty").hidden = state.runs.length > 0;
    const chip = $("#sweep-filter");
    chip.hidden = !state.sweep;
    chip.textContent = state.sweep ? "sweep " + state.sweep : "";
    for (const th of document.querySelectorAll("#runs th")) {
      th.classList.toggle("sorted-asc", th.dataset.key === state.sort.key && state.sort.dir > 0);
      th.classList.toggle("sorted-desc", th.dataset.key === state.sort.key && state.sort.dir < 0);
    }
  }

  // ----------------------------------------------------------------- detail
  function route() {
    const m = /^#run=(.+)$/.exec(location.hash);
    const id = m ? decodeURIComponent(m[1]) : null;
    if (id !== state.selected) select(id);
  }

  function select(id) {
    clearTimeout(state.timer);
    state.selected = id; state.stamp = null; state.detail = null; state.spikeIndex = -1; state.trajectory = null;
    $("#figures").replaceChildren();
    $("#trajectory-section").hidden = true;
    $("#trajectory")._view = null;
    $("#detail").hidden = !id;
    renderRuns();
    if (id) loadDetail();
  }

  function pointsWanted() {
    return Math.max(200, Math.min(4000, Math.round(($("#runs-section").clientWidth || 1000) * (window.devicePixelRatio || 1))));
  }

  async function loadDetail() {
    clearTimeout(state.timer);
    const id = state.selected;
    if (!id) return;
    let d = null;
    try {
      const q = "/api/run?id=" + encodeURIComponent(id) + "&points=" + pointsWanted() + (state.stamp ? "&since=" + encodeURIComponent(state.stamp) : "");
      d = await getJSON(q);
    } catch (e) {
      $("#detail-meta").textContent = "cannot load " + id + ": " + e.message;
      state.timer = setTimeout(loadDetail, state.pollS * 1000);
      return;
    }
    if (id !== state.selected) return;
    if (!d.unchanged) {
      state.detail = d; state.stamp = d.stamp;
      renderDetail(d);
    } else if (state.detail) {
      state.detail.status = d.status;
      renderMeta(state.detail);
    }
    if (d.status === "running") state.timer = setTimeout(loadDetail, state.pollS * 1000);
  }

  function renderMeta(d) {
    $("#detail-title").textContent = d.name + " ";
    $("#detail-title").append(el("span", { class: "badge " + d.status }, d.status));
    const m = d.meta || {};
    const parts = [m.creature, "config " + (m.config || "?"), m.scene, "seed " + m.seed];
    parts.push("step " + num(d.last_step) + (d.steps_total ? " of " + num(d.steps_total) : ""));
    if (d.frames) parts.push(d.frames.physics + " snapshots, " + d.frames.training + " training frames, " + d.frames.spikes + " spike windows");
    if (d.summary) parts.push("distance " + num(d.summary.distance_m, 2) + " m, falls " + num(d.summary.falls));
    if (d.truncated) parts.push("log ends inside a frame (still being written)");
    $("#detail-meta").textContent = parts.filter((p) => p).join(" · ");
  }

  function canvasFor(container, key, cls) {
    let c = container.querySelector('canvas[data-key="' + CSS.escape(key) + '"]');
    if (!c) { c = el("canvas", { class: "chart " + (cls || ""), "data-key": key, "data-points": "0" }); container.append(c); }
    return c;
  }

  function colorFor(label) {
    if (!(label in state.colors)) state.colors[label] = window.FlockeChart.PALETTE[Object.keys(state.colors).length % 10];
    return state.colors[label];
  }

  function renderDetail(d) {
    renderMeta(d);
    const root = $("#figures");
    const keep = new Set();
    for (const f of d.figures) {
      let box = root.querySelector('div.figure[data-figure="' + CSS.escape(f.key) + '"]');
      if (!box) { box = el("div", { class: "figure", "data-figure": f.key }); box.append(el("h3", {}, f.title)); root.append(box); }
      keep.add(f.key);
      for (const p of f.panels) {
        const c = canvasFor(box, f.key + "/" + p.key);
        const spec = { title: p.title, ylabel: p.ylabel, lines: p.lines, xmax: d.last_step,
          falls: p.marks ? d.falls : [], resets: p.marks ? d.resets : [] };
        const draw = (hover) => window.FlockeChart.line(c, { ...spec, hover });
        draw(null);
        c._redraw = draw;
        window.FlockeChart.attachHover(c, (x) => c._redraw(x));
      }
      for (const t of f.timelines) {
        const c = canvasFor(box, f.key + "/" + t.key, "timeline");
        for (const s of t.segments) colorFor(s[2]);
        window.FlockeChart.timeline(c, { ...t, xmax: d.last_step }, state.colors);
      }
    }
    for (const box of root.querySelectorAll("div.figure")) if (!keep.has(box.dataset.figure)) box.remove();
    renderSpikeChoice(d);
    if (d.trajectory) loadTrajectory(); else $("#trajectory-section").hidden = true;
    state.detailRendered++;
    document.body.dataset.detail = d.id;
    performance.mark("detail-rendered");
  }

  function renderSpikeChoice(d) {
    const sec = $("#spikes-section"), sel = $("#spike-window");
    sec.hidden = !d.spikes.length;
    if (!d.spikes.length) return;
    const prev = state.spikeIndex;
    sel.replaceChildren(...d.spikes.map((w) => el("option", { value: String(w.index) },
      "#" + (w.index + 1) + ": steps " + num(w.step) + "–" + num(w.step + w.steps) + " (" + num(w.n_spikes) + " spikes)")));
    const idx = prev >= 0 && prev < d.spikes.length ? prev : d.spikes.length - 1;
    sel.value = String(idx);
    if (idx !== prev) { state.spikeIndex = idx; loadSpikes(); }
  }

  // the map is fetched again whenever the run's files change, so it follows a run that is still writing
  async function loadTrajectory() {
    const id = state.selected;
    let d;
    try { d = await getJSON("/api/trajectory?id=" + encodeURIComponent(id) + "&points=" + pointsWanted()); }
    catch (e) { $("#trajectory-note").textContent = "cannot load the trajectory: " + e.message; return; }
    if (id !== state.selected) return;
    state.trajectory = d;
    renderTrajectory(d);
  }

  function renderTrajectory(d) {
    $("#trajectory-section").hidden = false;
    for (const l of d.labels) colorFor(l);
    window.FlockeChart.map($("#trajectory"), d, state.colors);
    const found = d.sources.filter((s) => s.outcome === "found").length;
    $("#trajectory-note").textContent = "· " + num(d.n) + " snapshots to step " + num(d.last_step) + ", " + num(d.sources.length) +
      " scent sources (" + num(found) + " found), " + num(d.falls.length) + " falls" + (d.shown < d.n ? "; " + num(d.shown) + " points drawn" : "") +
      " · wheel: zoom, drag: pan, double-click: whole path";
    state.trajectoryRendered++;
    document.body.dataset.trajectory = d.id;
    performance.mark("trajectory-rendered");
  }

  async function loadSpikes() {
    const id = state.selected, k = state.spikeIndex;
    let d;
    try { d = await getJSON("/api/spikes?id=" + encodeURIComponent(id) + "&window=" + k); }
    catch (e) { $("#spike-note").textContent = "cannot load spike window: " + e.message; return; }
    if (id !== state.selected || k !== state.spikeIndex) return;
    if (d.error) { $("#spike-note").textContent = d.error; return; }
    window.FlockeChart.raster($("#raster"), d);
    const lines = d.populations.map((p) => ({ label: p.name + " " + d.rates[p.name].toFixed(1) + " Hz", style: "step", x: d.bins.t, y: d.bins.rates[p.name] }));
    // (rates per bin are held from each bin's start until the next bin)
    window.FlockeChart.line($("#rates"), { title: "Population rates", ylabel: "Hz", lines, xmax: d.steps * d.dt });
    $("#spike-note").textContent = num(d.n_spikes) + " spikes of " + num(d.n_neurons) + " neurons over " + num(d.steps) + " steps from step " + num(d.step) +
      (d.shown < d.n_spikes ? "; " + num(d.shown) + " drawn (evenly thinned)" : "");
  }

  // ------------------------------------------------------------------ wiring
  for (const th of document.querySelectorAll("#runs th")) {
    th.addEventListener("click", () => {
      const key = th.dataset.key;
      state.sort = { key, dir: state.sort.key === key ? -state.sort.dir : 1 };
      renderRuns();
    });
  }
  $("#filter").addEventListener("input", (e) => { state.filter = e.target.value; renderRuns(); });
  $("#sweep-filter").addEventListener("click", () => { state.sweep = null; renderRuns(); });
  $("#spike-window").addEventListener("change", (e) => { state.spikeIndex = +e.target.value; loadSpikes(); });
  window.addEventListener("hashchange", route);
  let resizeTimer = null;
  window.addEventListener("resize", () => { clearTimeout(resizeTimer); resizeTimer = setTimeout(() => { if (state.detail) renderDetail(state.detail); }, 200); });

  window.flockeDashboard = {
    state,
    // points drawn in the run's charts (lines and timelines), for tests and curious users
    pointCount: () => [...document.querySelectorAll("#figures canvas")].reduce((n, c) => n + (+c.dataset.points || 0), 0),
    reload: loadList,
  };
  loadList();
})();
