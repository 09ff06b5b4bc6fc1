// syncsbc run viewer: one run (arena, metrics, beliefs, messages on one timeline) or a sweep store's table.
// Plain JavaScript and canvas; the data is the JSON in #syncsbc-data (typed arrays as base64, little-endian).
"use strict";
(function () {
  const T0 = performance.now();
  const D = JSON.parse(document.getElementById("syncsbc-data").textContent);
  const BEHAVIOR_COLORS = { aggregation: "#1f77b4", cyclic_pursuit: "#2ca02c", dispersal: "#d62728" };
  const NONE_COLOR = "#d0d0d0";
  const FAULT_COLORS = { partition: "#9467bd", one_way: "#e377c2", blackout: "#7f7f7f", isolate: "#8c564b", crash: "#17becf" };
  const FAULT_NAMES = { partition: "partition", one_way: "one-way cut", blackout: "radio off", isolate: "isolated", crash: "crashed" };
  const REASON_COLORS = { loss: "#ff7f0e", partition: "#9467bd", blackout: "#7f7f7f", crashed: "#000000", collision: "#e377c2",
                          out_of_range: "#bcbd22", queue_full: "#aec7e8", occluded: "#8c564b", unknown: "#555555" };
  const METRIC_COLORS = { scatter: "#1f77b4", radial_variance: "#ff7f0e", average_speed: "#2ca02c", angular_momentum: "#d62728", group_rotation: "#9467bd" };
  const GROUP_COLORS = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"];
  const LINK_DELIVERED = "#7b3294";
  const MARGIN_L = 52, MARGIN_R = 12;
  const api = { ready: false, errors: [], colors: { behaviors: BEHAVIOR_COLORS, none: NONE_COLOR, faults: FAULT_COLORS } };
  window.syncsbcView = api;

  function el(tag, attrs, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
    }
    for (const k of kids) e.append(k);
    return e;
  }
  function decode(b64, Type) {
    if (b64 === null || b64 === undefined) return null;
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Type(bytes.buffer);
  }
  function fmt(v, digits) { return v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toFixed(digits); }
  function lastAtOrBefore(arr, t) { // index of the last arr[i] <= t, -1 if none (arr sorted)
    let lo = 0, hi = arr.length - 1, ans = -1;
    while (lo <= hi) { const mid = (lo + hi) >> 1; if (arr[mid] <= t + 1e-9) { ans = mid; lo = mid + 1; } else hi = mid - 1; }
    return ans;
  }
  function behaviorColor(k) { return k < 0 ? NONE_COLOR : (BEHAVIOR_COLORS[D.meta.behaviors[k]] || "#444"); }
  function hexA(hex, a) { const n = parseInt(hex.slice(1), 16); return `rgba(${n >> 16},${(n >> 8) & 255},${n & 255},${a})`; }

  if (D.kind === "sweep") { sweepPage(); return; }

  // ------------------------------------------------------------------------------------------ data
  const meta = D.meta;
  const [AW, AH] = meta.arena_m;
  const R = meta.robot_radius_m;
  const tr = D.track;
  const N = tr.robots.length, TT = tr.T;
  const track = { t: decode(tr.t, Float64Array), x: decode(tr.x, Float32Array), y: decode(tr.y, Float32Array),
                  th: decode(tr.th, Float32Array), v: decode(tr.v, Float32Array), tof: decode(tr.tof, Float32Array),
                  det: decode(tr.det, Uint8Array), group: decode(tr.group, Uint16Array) };
  const robotIndex = new Map(tr.robots.map((r, j) => [r, j]));
  const duration = Math.max(meta.duration_s || 0, TT ? track.t[TT - 1] : 0, 1e-9);

  // beliefs per robot: sorted times, b and s classes, row index (for P)
  const bel = D.beliefs ? { t: decode(D.beliefs.t, Float64Array), robot: decode(D.beliefs.robot, Int32Array),
    b: decode(D.beliefs.b, Int8Array), s: decode(D.beliefs.s, Int8Array), P: decode(D.beliefs.P, Float32Array),
    anomaly: decode(D.beliefs.anomaly, Float32Array), K: D.beliefs.K } : null;
  const perRobot = tr.robots.map(() => ({ t: [], row: [] }));
  if (bel) {
    const order = Array.from(bel.t.keys()).sort((a, b) => bel.t[a] - bel.t[b] || a - b);
    for (const i of order) { const j = robotIndex.get(bel.robot[i]); if (j !== undefined) { perRobot[j].t.push(bel.t[i]); perRobot[j].row.push(i); } }
    for (const p of perRobot) p.t = Float64Array.from(p.t);
  }
  function beliefAt(j, t) { // {b, s, row} of robot j at time t (its last row at or before t)
    const p = perRobot[j]; const i = lastAtOrBefore(p.t, t);
    if (i < 0) return { b: -1, s: -1, row: -1 };
    const row = p.row[i]; return { b: bel.b[row], s: bel.s[row], row };
  }

  const M = D.messages;
  const links = M ? { t: decode(M.links.t, Float64Array), snd: decode(M.links.snd, Int32Array), rcv: decode(M.links.rcv, Int32Array),
                      code: decode(M.links.code, Int8Array), kind: decode(M.links.kind, Int8Array), lat: decode(M.links.lat, Float32Array) } : null;
  const byRobot = tr.robots.map(() => []); // link rows touching each robot, in time order
  if (links) for (let i = 0; i < links.t.length; i++) {
    const a = robotIndex.get(links.snd[i]), b = robotIndex.get(links.rcv[i]);
    if (a !== undefined) byRobot[a].push(i); if (b !== undefined && b !== a) byRobot[b].push(i);
  }
  const faults = D.faults || [];
  const crashes = faults.filter(f => f.kind === "crash");
  const blackouts = faults.filter(f => f.kind === "blackout");
  function active(f, t) { return t >= f.start_s - 1e-9 && t < f.end_s - 1e-9; }
  function crashedAt(robot, t) { return crashes.some(f => f.robots.includes(robot) && active(f, t)); }
  function radioOffAt(robot, t) { return blackouts.some(f => f.robots.includes(robot) && active(f, t)); }

  // ------------------------------------------------------------------------------------------ layout
  document.getElementById("title").textContent = `${meta.name}: ${meta.robots} robots, seed ${meta.seed}`;
  const seg0 = (meta.segments || [])[0] || {};
  document.getElementById("subtitle").textContent = [meta.description, meta.protocol ? `protocol ${meta.protocol}` : null,
    meta.radio_m ? `radio ${meta.radio_m} m` : null, `${duration.toFixed(1)} s`, meta.dir].filter(Boolean).join(" · ");
  const notes = document.getElementById("notes");
  for (const n of D.notes) notes.append(el("li", { text: "decimated: " + n }));
  if (D.back) document.getElementById("title").append(el("a", { class: "back", href: D.back, text: "← sweep" }));

  const main = document.getElementById("main");
  const left = el("div"), right = el("div");
  main.append(el("div", { class: "run" }, left, right));
  const arenaCard = el("div", { class: "card" }, el("h2", { text: "arena" }));
  const arenaCanvas = el("canvas", { id: "arena" });
  arenaCard.append(arenaCanvas);
  const legend = el("div", { class: "legend", id: "legend" });
  for (const b of meta.behaviors) legend.append(el("span", {}, el("span", { class: "sw", style: `background:${BEHAVIOR_COLORS[b]}` }), b.replace("_", " ")));
  legend.append(el("span", {}, el("span", { class: "sw", style: `background:${NONE_COLOR}` }), "no belief yet"));
  legend.append(el("span", { text: "fill: internal belief b · outline: synchronized belief s" }));
  legend.append(el("span", {}, el("span", { class: "ln", style: "border-color:#9e9e9e" }), "ToF ray"),
                el("span", {}, el("span", { class: "ln", style: "border-color:#e41a1c" }), "ToF ray on a robot"));
  if (links) {
    legend.append(el("span", {}, el("span", { class: "ln", style: `border-color:${LINK_DELIVERED}` }), "delivered"));
    for (const r of M.reasons) legend.append(el("span", {}, el("span", { class: "ln", style: `border-color:${REASON_COLORS[r] || "#555"};border-top-style:dashed` }), `dropped: ${r}`));
  }
  legend.append(el("span", { text: "✕ crashed · dashed ring: radio off · halo: radio group (when split)" }));
  arenaCard.append(legend);
  const layers = el("div", { class: "legend layers" });
  const layerOn = {};
  for (const [key, label, on] of [["rays", "ToF rays", true], ["links", "messages", true], ["groups", "radio groups", true], ["ids", "ids", N <= 30]]) {
    const box = el("input", { type: "checkbox", id: `layer-${key}` }); box.checked = on; layerOn[key] = on;
    box.addEventListener("change", () => { layerOn[key] = box.checked; draw(); });
    layers.append(el("label", {}, box, " " + label));
  }
  arenaCard.append(layers);
  const readout = el("div", { class: "readout", id: "readout" });
  arenaCard.append(readout);
  left.append(arenaCard);

  const controls = el("div", { class: "controls" });
  const playBtn = el("button", { id: "play", title: "play / pause (space)", text: "▶" });
  const speedSel = el("select", { id: "speed", title: "simulated seconds per second" });
  for (const s of [0.5, 1, 2, 5, 10, 20, 50]) { const o = el("option", { value: String(s), text: `${s}×` }); if (s === Math.max(1, Math.round(duration / 60))) o.selected = true; speedSel.append(o); }
  if (!speedSel.value) speedSel.value = "1";
  const scrub = el("input", { id: "scrub", type: "range", min: "0", max: String(duration), step: "any", value: "0" });
  const clock = el("span", { id: "clock" });
  controls.append(playBtn, speedSel, scrub, clock);

  const panels = [];
  function panelCard(id, title, height, drawStatic, legendItems) {
    const card = el("div", { class: "card panel" }, el("h2", { text: title }));
    const c = el("canvas", { id, "data-height": String(height) });
    card.append(c);
    if (legendItems && legendItems.length) {
      const lg = el("div", { class: "legend" });
      for (const [kind, color, text] of legendItems) lg.append(el("span", {}, el("span", { class: kind, style: kind === "ln" ? `border-color:${color}` : `background:${color}` }), text));
      card.append(lg);
    }
    right.append(card);
    const p = { id, canvas: c, height, drawStatic, layer: document.createElement("canvas") };
    panels.push(p);
    c.addEventListener("pointerdown", e => { seekFromPanel(p, e); c.setPointerCapture(e.pointerId); });
    c.addEventListener("pointermove", e => { if (e.buttons & 1) seekFromPanel(p, e); });
    return p;
  }
  function seekFromPanel(p, e) { const r = p.canvas.getBoundingClientRect(); setTime(tOf(p, e.clientX - r.left)); }
  function xOf(p, t) { return MARGIN_L + (p.w - MARGIN_L - MARGIN_R) * t / duration; }
  function tOf(p, x) { return Math.min(duration, Math.max(0, (x - MARGIN_L) / (p.w - MARGIN_L - MARGIN_R) * duration)); }

  const faultKinds = [...new Set(faults.map(f => f.kind))];
  const faultLegend = faultKinds.map(k => ["sq", hexA(FAULT_COLORS[k], 0.35), FAULT_NAMES[k]]);
  const commonLegend = [...faultLegend];
  const tgts = (meta.segments || []).filter(s => s.t_gt_s !== null && s.t_gt_s !== undefined);
  if (tgts.length) commonLegend.push(["ln", "#000", "t_GT"]);

  // fault strip + scrubber: the shared timeline
  const tlCard = el("div", { class: "card panel" }, el("h2", { text: "timeline: fault windows (scenario faults) — click or drag any panel to seek" }));
  tlCard.append(controls);
  right.append(tlCard);
  const faultRows = [...new Set(faults.map(f => f.label))];
  const stripH = Math.max(22, 16 * faultRows.length + 18);
  const strip = { id: "p-faults", canvas: el("canvas", { id: "p-faults" }), height: stripH, layer: document.createElement("canvas"), drawStatic: drawFaultStrip };
  tlCard.append(strip.canvas);
  panels.push(strip);
  strip.canvas.addEventListener("pointerdown", e => seekFromPanel(strip, e));
  scrub.style.marginLeft = "0";

  const metricNames = Object.keys(D.metrics.series);
  panelCard("p-metrics", "swarm metrics (each scaled to its own range; values at the cursor below the arena)", 150, drawMetrics,
    [...metricNames.map(m => ["ln", METRIC_COLORS[m] || "#333", m.replace("_", " ")]), ["sq", "rgba(246,193,65,0.35)", "converged"], ...commonLegend]);
  panelCard("p-groups", "radio groups (connected components within the nominal radio radius)", 60, drawGroups, [["ln", "#333", "groups"], ...faultLegend]);
  if (bel) {
    const laneH = Math.min(420, Math.max(160, N * 10));
    panelCard("p-lanes", "beliefs per robot: b (upper half of each lane) and s (lower half)", laneH, drawLanes,
      [...meta.behaviors.map(b => ["sq", BEHAVIOR_COLORS[b], b.replace("_", " ")]), ["sq", NONE_COLOR, "no belief yet"],
       ["ln", "#000", "sync instant t* (▼) and Δ"], ["ln", "#ffffff", "b formed t_b (white tick)"], ...commonLegend]);
  }
  if (M) {
    panelCard("p-rates", `messages per second (${M.rates.bin_s} s bins)`, 120, drawRates,
      [["ln", "#222", "sent"], ["ln", LINK_DELIVERED, "delivered"], ...M.reasons.map(r => ["ln", REASON_COLORS[r] || "#555", `dropped: ${r}`]), ...faultLegend]);
    const L = meta.messages && meta.messages.latency_s;
    const whole = L && L.p50 !== undefined && L.p50 !== null ? `; whole run p50 ${fmt(L.p50 * 1e3, 1)}, p95 ${fmt(L.p95 * 1e3, 1)}, p99 ${fmt(L.p99 * 1e3, 1)} ms` : "";
    panelCard("p-latency", `delivery latency percentiles per bin (ms)${whole}`, 100, drawLatency,
      [["ln", "#1f77b4", "p50"], ["ln", "#ff7f0e", "p95"], ["ln", "#d62728", "p99"], ...faultLegend]);
  }

  // ------------------------------------------------------------------------------------------ static layers
  function shadeFaults(p, ctx, top, bottom) {
    for (const f of faults) {
      const x0 = xOf(p, f.start_s), x1 = xOf(p, Math.min(f.end_s, duration));
      ctx.fillStyle = hexA(FAULT_COLORS[f.kind] || "#888", f.kind === "crash" ? 0.14 : 0.2);
      ctx.fillRect(x0, top, Math.max(1, x1 - x0), bottom - top);
    }
  }
  function timeAxis(p, ctx, bottom, labels) {
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.beginPath(); ctx.moveTo(MARGIN_L, bottom + 0.5); ctx.lineTo(p.w - MARGIN_R, bottom + 0.5); ctx.stroke();
    const step = niceStep(duration / 8);
    ctx.fillStyle = "#555"; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "top";
    for (let t = 0; t <= duration + 1e-9; t += step) {
      const x = xOf(p, t); ctx.beginPath(); ctx.moveTo(x + 0.5, bottom); ctx.lineTo(x + 0.5, bottom + 3); ctx.stroke();
      if (labels) ctx.fillText(`${+t.toFixed(3)}${t === 0 ? " s" : ""}`, x, bottom + 3);
    }
  }
  function niceStep(x) { const e = Math.pow(10, Math.floor(Math.log10(x))); for (const m of [1, 2, 5, 10]) if (m * e >= x) return m * e; return 10 * e; }
  function tgtLines(p, ctx, top, bottom) {
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1.3; ctx.fillStyle = "#000"; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "left"; ctx.textBaseline = "top";
    for (const s of tgts) { const x = xOf(p, s.t_gt_s); ctx.beginPath(); ctx.moveTo(x, top); ctx.lineTo(x, bottom); ctx.stroke(); ctx.fillText(`t_GT ${s.t_gt_s.toFixed(1)} s`, x + 3, top + 1); }
  }
  function yAxis(ctx, top, bottom, lo, hi, unit) {
    ctx.fillStyle = "#555"; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "right"; ctx.textBaseline = "middle";
    ctx.fillText(`${+hi.toPrecision(3)}${unit || ""}`, MARGIN_L - 4, top + 5); ctx.fillText(`${+lo.toPrecision(3)}`, MARGIN_L - 4, bottom - 5);
  }
  function line(p, ctx, ts, vs, lo, hi, top, bottom, color, width, stepped) {
    ctx.strokeStyle = color; ctx.lineWidth = width || 1.2; ctx.beginPath();
    let pen = false, py = 0;
    for (let i = 0; i < ts.length; i++) {
      const v = vs[i];
      if (v === null || v === undefined || Number.isNaN(v)) { pen = false; continue; }
      const x = xOf(p, ts[i]), y = bottom - (bottom - top) * (hi > lo ? (v - lo) / (hi - lo) : 0.5);
      if (!pen) ctx.moveTo(x, y); else if (stepped) { ctx.lineTo(x, py); ctx.lineTo(x, y); } else ctx.lineTo(x, y);
      pen = true; py = y;
    }
    ctx.stroke();
  }
  function drawFaultStrip(p, ctx) {
    const bottom = p.height - 14;
    ctx.fillStyle = "#f4f4f6"; ctx.fillRect(MARGIN_L, 0, p.w - MARGIN_L - MARGIN_R, bottom);
    ctx.font = "10px system-ui, sans-serif"; ctx.textBaseline = "middle";
    faults.forEach(f => {
      const row = faultRows.indexOf(f.label), y = 2 + row * 16;
      const x0 = xOf(p, f.start_s), x1 = xOf(p, Math.min(f.end_s, duration));
      ctx.fillStyle = FAULT_COLORS[f.kind] || "#888"; ctx.fillRect(x0, y, Math.max(2, x1 - x0), 13);
      ctx.fillStyle = "#fff"; ctx.textAlign = "left";
      const text = `${f.label} ${f.start_s.toFixed(0)}–${f.end_s.toFixed(0)} s`;
      if (ctx.measureText(text).width < x1 - x0 - 6) ctx.fillText(text, x0 + 3, y + 7);
      else { ctx.fillStyle = "#333"; ctx.fillText(text, Math.min(x1 + 3, p.w - MARGIN_R - ctx.measureText(text).width), y + 7); }
    });
    if (!faults.length) { ctx.fillStyle = "#777"; ctx.textAlign = "right"; ctx.fillText("no faults in this scenario", p.w - MARGIN_R - 4, bottom / 2); }
    tgtLines(p, ctx, 0, bottom);
    timeAxis(p, ctx, bottom, true);
  }
  function drawMetrics(p, ctx) {
    const top = 14, bottom = p.height - 14, m = D.metrics;
    if (m.converged) { ctx.fillStyle = "rgba(246,193,65,0.3)"; for (let i = 0; i < m.t.length; i++) if (m.converged[i]) { const x0 = xOf(p, m.t[i]), x1 = xOf(p, i + 1 < m.t.length ? m.t[i + 1] : duration); ctx.fillRect(x0, top, x1 - x0 + 0.5, bottom - top); } }
    shadeFaults(p, ctx, top, bottom);
    for (const name of metricNames) {
      const vs = m.series[name].filter(v => v !== null);
      const lo = Math.min(0, ...vs), hi = Math.max(...vs, lo + 1e-9);
      line(p, ctx, m.t, m.series[name], lo, hi, top, bottom, METRIC_COLORS[name] || "#333", 1.2);
    }
    yAxis(ctx, top, bottom, 0, 1, " ×max");
    tgtLines(p, ctx, 0, bottom);
    timeAxis(p, ctx, bottom, true);
  }
  function drawGroups(p, ctx) {
    const top = 6, bottom = p.height - 14, g = D.metrics.groups, gt = D.metrics.groups_t;
    shadeFaults(p, ctx, top, bottom);
    const hi = Math.max(2, ...g);
    line(p, ctx, gt, g, 0, hi, top, bottom, "#333", 1.4, true);
    ctx.fillStyle = "#555"; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "right"; ctx.textBaseline = "middle";
    for (const v of [1, hi]) ctx.fillText(String(v), MARGIN_L - 4, bottom - (bottom - top) * v / hi);
    tgtLines(p, ctx, 0, bottom);
    timeAxis(p, ctx, bottom, false);
  }
  function laneGeom(p) { const top = 16, bottom = p.height - 14; return { top, bottom, h: (bottom - top) / N }; }
  function drawLanes(p, ctx) {
    const { top, bottom, h } = laneGeom(p);
    for (let j = 0; j < N; j++) {
      const pr = perRobot[j], y = top + j * h;
      for (const [half, key] of [[0, "b"], [1, "s"]]) {
        ctx.fillStyle = NONE_COLOR; ctx.fillRect(MARGIN_L, y + half * h / 2, p.w - MARGIN_L - MARGIN_R, h / 2);
        for (let i = 0; i < pr.t.length; i++) {
          const k = bel[key][pr.row[i]]; if (k < 0) continue;
          const x0 = xOf(p, pr.t[i]), x1 = xOf(p, i + 1 < pr.t.length ? pr.t[i + 1] : duration);
          ctx.fillStyle = behaviorColor(k); ctx.fillRect(x0, y + half * h / 2, Math.max(0.5, x1 - x0), h / 2);
        }
      }
    }
    shadeFaults(p, ctx, top, bottom);
    // robot ticks: integers, thinned to fit
    ctx.fillStyle = "#555"; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "right"; ctx.textBaseline = "middle";
    const every = Math.max(1, Math.ceil(12 / h));
    for (let j = 0; j < N; j += every) ctx.fillText(`robot ${tr.robots[j]}`, MARGIN_L - 4, top + (j + 0.5) * h);
    for (const s of D.sync) {
      ctx.strokeStyle = "#fff"; ctx.lineWidth = 1.5;
      s.t_b.forEach((tb, j) => { if (tb === null || j >= N) return; const x = xOf(p, tb); ctx.beginPath(); ctx.moveTo(x, top + j * h); ctx.lineTo(x, top + (j + 0.5) * h); ctx.stroke(); });
      ctx.fillStyle = "#000"; ctx.strokeStyle = "#000";
      const stars = s.t_star.map((ts, j) => [ts, j]).filter(([ts, j]) => ts !== null && j < N);
      for (const [ts, j] of stars) { const x = xOf(p, ts), y = top + (j + 0.5) * h; ctx.beginPath(); ctx.moveTo(x - 4, y - Math.min(5, h / 2)); ctx.lineTo(x + 4, y - Math.min(5, h / 2)); ctx.lineTo(x, y + Math.min(3, h / 2)); ctx.closePath(); ctx.fill(); }
      if (stars.length) {
        const t0 = Math.min(...stars.map(a => a[0])), t1 = Math.max(...stars.map(a => a[0]));
        const x0 = xOf(p, t0), x1 = xOf(p, t1);
        ctx.lineWidth = 1.2; ctx.beginPath(); ctx.moveTo(x0, 4); ctx.lineTo(x0, 12); ctx.moveTo(x0, 8); ctx.lineTo(x1, 8); ctx.moveTo(x1, 4); ctx.lineTo(x1, 12); ctx.stroke();
        ctx.textAlign = x1 > p.w - 140 ? "right" : "left"; ctx.textBaseline = "middle"; ctx.font = "bold 11px system-ui, sans-serif";
        const d = s.delta_s === null || s.delta_s === undefined ? "Δ n/a" : `Δ = ${s.delta_s.toFixed(2)} s${s.delta_censored ? " (censored)" : ""}`;
        ctx.fillText(`${d}, ${s.concluded ?? stars.length}/${s.n_robots ?? N} synchronized`, ctx.textAlign === "left" ? x1 + 5 : x0 - 5, 8);
      }
    }
    tgtLines(p, ctx, top, bottom);
    timeAxis(p, ctx, bottom, true);
  }
  function drawRates(p, ctx) {
    const top = 6, bottom = p.height - 14, r = M.rates, nb = r.sent.length;
    const ts = Array.from({ length: nb + 1 }, (_, i) => i * r.bin_s);
    const per = a => [...a.map(v => v / r.bin_s), a.length ? a[a.length - 1] / r.bin_s : 0];
    const series = [[per(r.sent), "#222"], [per(r.delivered), LINK_DELIVERED], ...M.reasons.map(k => [per(r.dropped[k]), REASON_COLORS[k] || "#555"])];
    const hi = Math.max(1, ...series.map(s => Math.max(...s[0])));
    shadeFaults(p, ctx, top, bottom);
    for (const [vs, c] of series) line(p, ctx, ts, vs, 0, hi, top, bottom, c, 1.1, true);
    yAxis(ctx, top, bottom, 0, hi, "/s");
    tgtLines(p, ctx, 0, bottom);
    timeAxis(p, ctx, bottom, false);
  }
  function drawLatency(p, ctx) {
    const top = 6, bottom = p.height - 14, r = M.rates;
    const ts = r.p50.map((_, i) => (i + 0.5) * r.bin_s);
    const ms = a => a.map(v => v === null ? null : v * 1000);
    const all = [...ms(r.p50), ...ms(r.p99)].filter(v => v !== null);
    const hi = all.length ? Math.max(...all) * 1.05 : 1, lo = 0;
    shadeFaults(p, ctx, top, bottom);
    line(p, ctx, ts, ms(r.p50), lo, hi, top, bottom, "#1f77b4", 1.2);
    line(p, ctx, ts, ms(r.p95), lo, hi, top, bottom, "#ff7f0e", 1.2);
    line(p, ctx, ts, ms(r.p99), lo, hi, top, bottom, "#d62728", 1.2);
    yAxis(ctx, top, bottom, lo, hi, " ms");
    tgtLines(p, ctx, 0, bottom);
    timeAxis(p, ctx, bottom, true);
  }

  // ------------------------------------------------------------------------------------------ sizing
  const dpr = window.devicePixelRatio || 1;
  let arena = { w: 0, h: 0, s: 1, ox: 0, oy: 0 };
  function resize() {
    const aw = arenaCanvas.clientWidth || 400;
    const ah = Math.round(aw * AH / AW);
    arenaCanvas.style.height = ah + "px";
    arenaCanvas.width = Math.round(aw * dpr); arenaCanvas.height = Math.round(ah * dpr);
    const pad = 6, s = Math.min((aw - 2 * pad) / AW, (ah - 2 * pad) / AH);
    arena = { w: aw, h: ah, s, ox: (aw - s * AW) / 2, oy: (ah - s * AH) / 2 };
    for (const p of panels) {
      const w = p.canvas.clientWidth || 600;
      p.w = w; p.canvas.style.height = p.height + "px";
      p.canvas.width = Math.round(w * dpr); p.canvas.height = Math.round(p.height * dpr);
      p.layer.width = p.canvas.width; p.layer.height = p.canvas.height;
      const ctx = p.layer.getContext("2d"); ctx.setTransform(dpr, 0, 0, dpr, 0, 0); ctx.clearRect(0, 0, w, p.height);
      p.drawStatic(p, ctx);
    }
    scrub.style.marginLeft = "0";
    draw();
  }
  function toPx(x, y) { return [arena.ox + x * arena.s, arena.oy + (AH - y) * arena.s]; }

  // ------------------------------------------------------------------------------------------ frame
  let now = 0, playing = false, lastFrame = 0;
  function sampleAt(t) { return Math.max(0, lastAtOrBefore(track.t, t)); }
  function draw() {
    const t = now, k = sampleAt(t), base = k * N;
    const ctx = arenaCanvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, arena.w, arena.h);
    const [ax0, ay0] = toPx(0, AH);
    ctx.strokeStyle = "#333"; ctx.lineWidth = 2; ctx.strokeRect(ax0, ay0, AW * arena.s, AH * arena.s);
    const rp = Math.max(2, R * arena.s);
    const px = new Float64Array(N), py = new Float64Array(N);
    for (let j = 0; j < N; j++) { const [a, b] = toPx(track.x[base + j], track.y[base + j]); px[j] = a; py[j] = b; }
    let nGroups = 1;
    for (let j = 0; j < N; j++) nGroups = Math.max(nGroups, track.group[base + j] + 1);
    if (layerOn.groups && nGroups > 1) {
      for (let j = 0; j < N; j++) { ctx.fillStyle = hexA(GROUP_COLORS[track.group[base + j] % GROUP_COLORS.length], 0.28); ctx.beginPath(); ctx.arc(px[j], py[j], rp * 2.1, 0, 2 * Math.PI); ctx.fill(); }
    }
    // Batched drawing: one path per colour (a stroke or fill call per robot made 100 robots slow).
    let drawnLinks = 0;
    if (links && layerOn.links) {
      const win = Math.max(0.25, Number(speedSel.value) / 30), AGES = 4;
      const paths = new Map(), crosses = new Map(); // key code*AGES+age -> Path2D; code -> Path2D
      let i = lastAtOrBefore(links.t, t);
      for (; i >= 0 && links.t[i] > t - win && drawnLinks < 4000; i--, drawnLinks++) {
        const a = robotIndex.get(links.snd[i]), b = robotIndex.get(links.rcv[i]);
        if (a === undefined || b === undefined) continue;
        const code = links.code[i], age = Math.min(AGES - 1, Math.floor((t - links.t[i]) / win * AGES)), key = code * AGES + age;
        if (!paths.has(key)) paths.set(key, new Path2D());
        const path = paths.get(key); path.moveTo(px[a], py[a]); path.lineTo(px[b], py[b]);
        if (code !== 0) {
          if (!crosses.has(code)) crosses.set(code, new Path2D());
          const c = crosses.get(code), mx = (px[a] + px[b]) / 2, my = (py[a] + py[b]) / 2;
          c.moveTo(mx - 3, my - 3); c.lineTo(mx + 3, my + 3); c.moveTo(mx + 3, my - 3); c.lineTo(mx - 3, my + 3);
        }
      }
      ctx.lineWidth = 1;
      for (const [key, path] of paths) {
        const code = Math.floor(key / AGES), fade = 1 - (key % AGES) / AGES;
        const color = code === 0 ? LINK_DELIVERED : (REASON_COLORS[M.reasons[code - 1]] || "#555555");
        ctx.strokeStyle = hexA(color, 0.85 * fade + 0.1); ctx.setLineDash(code === 0 ? [] : [4, 3]); ctx.stroke(path);
      }
      ctx.setLineDash([]);
      for (const [code, path] of crosses) { ctx.strokeStyle = REASON_COLORS[M.reasons[code - 1]] || "#555555"; ctx.stroke(path); }
    }
    if (layerOn.rays) {
      ctx.save(); ctx.beginPath(); ctx.rect(ax0, ay0, AW * arena.s, AH * arena.s); ctx.clip();
      const clear = new Path2D(), seen = new Path2D();
      for (let j = 0; j < N; j++) {
        const d = track.tof[base + j]; if (Number.isNaN(d)) continue;
        const th = track.th[base + j], c = Math.cos(th), s = Math.sin(th), path = track.det[base + j] ? seen : clear;
        const ex = px[j] + rp * c, ey = py[j] - rp * s;
        path.moveTo(ex, ey); path.lineTo(ex + d * arena.s * c, ey - d * arena.s * s);
      }
      ctx.strokeStyle = "#9e9e9e"; ctx.lineWidth = 1; ctx.stroke(clear);
      ctx.strokeStyle = "#e41a1c"; ctx.lineWidth = 2; ctx.stroke(seen);
      ctx.restore();
    }
    const ring = Math.max(1.5, Math.min(4, rp * 0.3));
    const tiny = rp < 4; // a few pixels: a plain disc in the colour of b (no outline, heading or s ring)
    const fills = new Map(), rings = new Map(), outline = new Path2D(), heads = new Path2D(), crossed = new Path2D(), off = new Path2D();
    const downs = [];
    const add = (map, key) => { if (!map.has(key)) map.set(key, new Path2D()); return map.get(key); };
    for (let j = 0; j < N; j++) {
      const r = tr.robots[j], st = bel ? beliefAt(j, t) : { b: -1, s: -1 };
      if (crashedAt(r, t)) { downs.push([j, st]); continue; }
      const f = add(fills, st.b); f.moveTo(px[j] + rp, py[j]); f.arc(px[j], py[j], rp, 0, 2 * Math.PI);
      if (tiny) continue;
      if (st.s >= 0) { const g = add(rings, st.s); g.moveTo(px[j] + rp - ring / 2, py[j]); g.arc(px[j], py[j], rp - ring / 2, 0, 2 * Math.PI); }
      outline.moveTo(px[j] + rp, py[j]); outline.arc(px[j], py[j], rp, 0, 2 * Math.PI);
      const th = track.th[base + j]; heads.moveTo(px[j], py[j]); heads.lineTo(px[j] + rp * Math.cos(th), py[j] - rp * Math.sin(th));
      if (radioOffAt(r, t)) { off.moveTo(px[j] + rp * 1.6, py[j]); off.arc(px[j], py[j], rp * 1.6, 0, 2 * Math.PI); }
    }
    for (const [k, path] of fills) { ctx.fillStyle = behaviorColor(k); ctx.fill(path); }
    ctx.lineWidth = ring;
    for (const [k, path] of rings) { ctx.strokeStyle = behaviorColor(k); ctx.stroke(path); }
    ctx.strokeStyle = "#222"; ctx.lineWidth = 0.8; ctx.stroke(outline);
    ctx.strokeStyle = "#111"; ctx.lineWidth = Math.max(1, rp * 0.18); ctx.stroke(heads);
    for (const [j, st] of downs) { // crashed: faded, crossed
      ctx.globalAlpha = 0.45; ctx.fillStyle = behaviorColor(st.b);
      ctx.beginPath(); ctx.arc(px[j], py[j], rp, 0, 2 * Math.PI); ctx.fill();
      if (!tiny) { ctx.strokeStyle = "#222"; ctx.lineWidth = 0.8; ctx.stroke(); }
      ctx.globalAlpha = 1;
      const q = rp * 0.9; crossed.moveTo(px[j] - q, py[j] - q); crossed.lineTo(px[j] + q, py[j] + q); crossed.moveTo(px[j] + q, py[j] - q); crossed.lineTo(px[j] - q, py[j] + q);
      if (radioOffAt(tr.robots[j], t)) { off.moveTo(px[j] + rp * 1.6, py[j]); off.arc(px[j], py[j], rp * 1.6, 0, 2 * Math.PI); }
    }
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.stroke(crossed);
    ctx.strokeStyle = "#555"; ctx.lineWidth = 1.2; ctx.setLineDash([3, 3]); ctx.stroke(off); ctx.setLineDash([]);
    if (layerOn.ids) {
      ctx.fillStyle = "#333"; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "left"; ctx.textBaseline = "top";
      for (let j = 0; j < N; j++) ctx.fillText(String(tr.robots[j]), px[j] + rp * 0.8, py[j] + rp * 0.6);
    }
    // overlay: time, behavior, active faults
    const seg = segmentAt(t);
    ctx.font = "bold 12px system-ui, sans-serif"; ctx.textAlign = "left"; ctx.textBaseline = "top";
    ctx.fillStyle = BEHAVIOR_COLORS[seg.behavior] || "#222";
    const conv = seg.t_gt_s !== null && seg.t_gt_s !== undefined && t >= seg.t_gt_s;
    ctx.fillText(`${(seg.behavior || "no behavior").replace("_", " ")}${seg.controller ? ` (${seg.controller})` : ""}${conv ? " · converged" : ""}`, ax0 + 6, ay0 + 5);
    ctx.font = "11px system-ui, sans-serif"; let yy = ay0 + 21;
    for (const f of faults) if (active(f, t)) { ctx.fillStyle = FAULT_COLORS[f.kind]; ctx.fillText(f.label, ax0 + 6, yy); yy += 14; }
    if (nGroups > 1) { ctx.fillStyle = "#333"; ctx.fillText(`${nGroups} radio groups`, ax0 + 6, yy); }
    for (const p of panels) {
      const c = p.canvas.getContext("2d"); c.setTransform(1, 0, 0, 1, 0, 0); c.clearRect(0, 0, p.canvas.width, p.canvas.height);
      c.drawImage(p.layer, 0, 0); c.setTransform(dpr, 0, 0, dpr, 0, 0);
      const x = xOf(p, t); c.strokeStyle = "#e6550d"; c.lineWidth = 1.5; c.beginPath(); c.moveTo(x, 0); c.lineTo(x, p.height); c.stroke();
    }
    clock.textContent = `t = ${t.toFixed(2)} s`;
    if (Number(scrub.value) !== t) scrub.value = String(t);
    readout.textContent = metricReadout(t) + (links ? `  links drawn ${drawnLinks}` : "");
    api.frame = { t, sample: k, sample_t: track.t[k], groups: nGroups, links: drawnLinks };
  }
  function segmentAt(t) { const segs = meta.segments || [{}]; for (let i = segs.length - 1; i >= 0; i--) if (t >= (segs[i].start_s || 0)) return segs[i]; return segs[0] || {}; }
  function metricReadout(t) {
    const m = D.metrics, i = Math.max(0, lastAtOrBefore(m.t, t));
    return metricNames.map(n => `${n} ${fmt(m.series[n][i], 4)}`).join("  ");
  }
  function setTime(t) { now = Math.min(duration, Math.max(0, Number(t) || 0)); draw(); }

  // ------------------------------------------------------------------------------------------ interaction
  scrub.addEventListener("input", () => { playing = false; playBtn.textContent = "▶"; setTime(Number(scrub.value)); });
  playBtn.addEventListener("click", () => togglePlay());
  document.addEventListener("keydown", e => { if (e.code === "Space" && e.target.tagName !== "SELECT") { e.preventDefault(); togglePlay(); } });
  function togglePlay() {
    playing = !playing; playBtn.textContent = playing ? "❚❚" : "▶";
    if (playing) { if (now >= duration) now = 0; lastFrame = performance.now(); requestAnimationFrame(tick); }
  }
  function tick(ts) {
    if (!playing) return;
    const dt = Math.min(0.25, (ts - lastFrame) / 1000); lastFrame = ts;
    now = Math.min(duration, now + dt * Number(speedSel.value));
    draw();
    if (now >= duration) { playing = false; playBtn.textContent = "▶"; return; }
    requestAnimationFrame(tick);
  }
  const tip = document.getElementById("tip");
  arenaCanvas.addEventListener("pointermove", e => {
    const r = arenaCanvas.getBoundingClientRect(), mx = e.clientX - r.left, my = e.clientY - r.top;
    const base = sampleAt(now) * N, rp = Math.max(2, R * arena.s);
    let best = -1, bd = Math.max(8, rp * 1.5) ** 2;
    for (let j = 0; j < N; j++) { const [a, b] = toPx(track.x[base + j], track.y[base + j]); const d = (a - mx) ** 2 + (b - my) ** 2; if (d < bd) { bd = d; best = j; } }
    if (best < 0) { tip.hidden = true; return; }
    tip.textContent = robotText(best, now); tip.hidden = false;
    tip.style.left = Math.min(window.innerWidth - 340, e.clientX + 14) + "px"; tip.style.top = (e.clientY + 14) + "px";
  });
  arenaCanvas.addEventListener("pointerleave", () => { tip.hidden = true; });
  function robotText(j, t) {
    const k = sampleAt(t), i = k * N + j, r = tr.robots[j], names = meta.behaviors;
    const lines = [`robot ${r}   t = ${t.toFixed(2)} s (sample ${track.t[k].toFixed(2)} s)`,
      `x ${fmt(track.x[i], 3)} m  y ${fmt(track.y[i], 3)} m  θ ${fmt(track.th[i], 2)} rad  v ${fmt(track.v[i], 3)} m/s`,
      `ToF ${Number.isNaN(track.tof[i]) ? "no reading yet" : fmt(track.tof[i], 3) + " m"}${track.det[i] ? " (a robot)" : ""}   radio group ${track.group[i]}`];
    if (crashedAt(r, t)) lines.push("CRASHED");
    if (radioOffAt(r, t)) lines.push("radio off");
    if (bel) {
      const st = beliefAt(j, t);
      const name = k2 => k2 < 0 ? "none" : names[k2];
      lines.push(`b ${name(st.b)}   s ${name(st.s)}`);
      if (st.row >= 0 && bel.K) lines.push("P " + Array.from(bel.P.slice(st.row * bel.K, (st.row + 1) * bel.K)).map((v, q) => `${names[q] || q} ${fmt(v, 3)}`).join("  "));
      if (st.row >= 0 && bel.anomaly) lines.push(`anomaly ${fmt(bel.anomaly[st.row], 3)}`);
      for (const s of D.sync) { if (s.t_b[j] !== null && s.t_b[j] !== undefined) lines.push(`t_b ${fmt(s.t_b[j], 2)} s   t* ${fmt(s.t_star[j], 2)} s`); }
    }
    if (links) {
      const rows = byRobot[j]; let n = lastAtOrBefore(rows.map(q => links.t[q]), t);
      lines.push("last messages:");
      let shown = 0;
      for (; n >= 0 && shown < 6; n--, shown++) {
        const q = rows[n], code = links.code[q], kind = links.kind[q] >= 0 ? M.kinds[links.kind[q]] : "";
        const dir = links.snd[q] === r ? `→ ${links.rcv[q]}` : `← ${links.snd[q]}`;
        lines.push(`  ${links.t[q].toFixed(3)} s ${kind} ${dir} ${code === 0 ? `delivered (${fmt(links.lat[q] * 1e3, 1)} ms)` : "dropped: " + M.reasons[code - 1]}`);
      }
      if (!shown) lines.push("  none yet");
    }
    return lines.join("\n");
  }
  window.addEventListener("resize", resize);
  window.addEventListener("error", e => api.errors.push(String(e.message)));

  // test and automation hooks
  Object.assign(api, {
    setTime, time: () => now, toPixel: toPx, robotRadiusPx: () => Math.max(2, R * arena.s), dpr,
    panelX: (id, t) => { const p = panels.find(q => q.id === id); return p ? xOf(p, t) : null; },
    faultRow: label => { const row = faultRows.indexOf(label); return row < 0 ? null : { top: 2 + row * 16, height: 13 }; },
    robotText: (robot, t) => robotText(robotIndex.get(robot), t),
    notes: D.notes, faults, play: () => { if (!playing) togglePlay(); }, pause: () => { if (playing) togglePlay(); },
  });
  resize();
  api.loadMs = performance.now() - T0;
  api.ready = true;
  document.body.dataset.ready = "1";

  // ------------------------------------------------------------------------------------------ sweep page
  function sweepPage() {
    const m = D.meta;
    document.getElementById("title").textContent = `sweep ${m.name}: ${m.runs_finished} of ${m.runs_planned || m.runs_finished} runs finished`;
    document.getElementById("subtitle").textContent = [m.source, m.dir].filter(Boolean).join(" · ");
    const main = document.getElementById("main");
    const withPages = D.rows.filter(r => r[r.length - 1]).length;
    main.append(el("p", { text: withPages ? `Click a row to open its run (${withPages} runs kept with --keep-runs). Click a column to sort.`
      : "No run directories were kept (sweep --keep-runs keeps them); the table shows the store's records. Click a column to sort." }));
    const table = el("table", { class: "runs", id: "runs" });
    const head = el("tr");
    D.columns.forEach((c, i) => { const th = el("th", { text: c }); th.addEventListener("click", () => sortBy(i)); head.append(th); });
    table.append(el("thead", {}, head));
    const body = el("tbody");
    table.append(body);
    main.append(table);
    let sortCol = -1, asc = true;
    function cell(v) { if (v === null || v === undefined) return "–"; if (typeof v === "number") return Number.isInteger(v) ? String(v) : String(+v.toPrecision(4)); return String(v); }
    function render() {
      body.replaceChildren();
      for (const row of D.rows) {
        const link = row[row.length - 1];
        const tr = el("tr", { class: link ? "open" : "closed", "data-id": String(row[0]) });
        if (link) { tr.addEventListener("click", () => { window.location.href = link; }); tr.title = "open this run"; } else tr.title = "run directory not kept";
        D.columns.forEach((_, i) => tr.append(el("td", { text: cell(row[i]) })));
        body.append(tr);
      }
    }
    function sortBy(i) {
      asc = sortCol === i ? !asc : true; sortCol = i;
      D.rows.sort((a, b) => { const x = a[i], y = b[i]; if (x === y) return 0; if (x === null) return 1; if (y === null) return -1; return (x < y ? -1 : 1) * (asc ? 1 : -1); });
      render();
    }
    render();
    window.addEventListener("error", e => api.errors.push(String(e.message)));
    api.loadMs = performance.now() - T0; api.ready = true; document.body.dataset.ready = "1";
  }
})();
