// tether viewer: animates one run from the JSON embedded in the page (see viewer/mod.rs for
// its fields). Only the current frame is drawn; the charts are drawn once and the cursor on
// top. After every frame, document.body.dataset.step holds the step shown, and
// window.tetherView.project(x, y) gives a world point's position in CSS pixels of the page.
"use strict";
(function () {
  const errors = [];
  const noteError = (msg) => {
    errors.push(String(msg));
    document.body.dataset.errors = errors.join(" | ");
  };
  window.addEventListener("error", (e) => noteError(e.message));
  window.addEventListener("unhandledrejection", (e) => noteError(e.reason));
  const consoleError = console.error.bind(console);
  console.error = (...args) => {
    noteError(args.join(" "));
    consoleError(...args);
  };

  const D = JSON.parse(document.getElementById("data").textContent);
  const T = D.steps.length;
  const N = D.agents;
  const $ = (id) => document.getElementById(id);

  // ---- per-frame arrays, precomputed once ----
  const ps = D.position_scale, us = D.input_scale;
  const X = D.x.map((a) => Float64Array.from(a, (v) => (v === null ? NaN : v / ps)));
  const Y = D.y.map((a) => Float64Array.from(a, (v) => (v === null ? NaN : v / ps)));
  const UX = D.ux.map((a) => Float64Array.from(a, (v) => (v === null ? NaN : v / us)));
  const UY = D.uy.map((a) => Float64Array.from(a, (v) => (v === null ? NaN : v / us)));
  const U = X.map((_, i) => UX[i].map((ux, t) => Math.hypot(ux, UY[i][t])));
  // bodies (double, unicycle): velocity (m per step) and heading (rad) per agent and frame
  const B = D.body;
  const scaled = (a, k) => a.map((r) => Float64Array.from(r, (v) => (v === null ? NaN : v / k)));
  const VX = B && scaled(B.vx, us), VY = B && scaled(B.vy, us), HD = B && scaled(B.heading, B.heading_scale);
  const frameOf = new Map(D.steps.map((k, t) => [k, t]));
  const frameAt = (k) => {
    if (frameOf.has(k)) return frameOf.get(k);
    let t = 0;
    while (t + 1 < T && D.steps[t + 1] <= k) t++;
    return t;
  };

  // ---- colours: one hue per follower, the leader black ----
  function hsl(h, s, l) {
    const a = s * Math.min(l, 1 - l);
    const f = (n) => {
      const k = (n + h / 30) % 12;
      return Math.round(255 * (l - a * Math.max(-1, Math.min(k - 3, 9 - k, 1))));
    };
    return [f(0), f(8), f(4)];
  }
  const RGB = [];
  for (let id = 1; id <= N; id++) {
    RGB[id] = id === D.leader ? [20, 20, 20] : hsl(((id - 1) * 137.508) % 360, 0.75, 0.45);
  }
  const css = (id, alpha) => {
    const [r, g, b] = RGB[id];
    return alpha === undefined ? `rgb(${r},${g},${b})` : `rgba(${r},${g},${b},${alpha})`;
  };

  // ---- events ----
  const KINDS = {
    link_deactivated: ["#d9822b", "link off"],
    link_reactivated: ["#3c9a5f", "link on"],
    fallback: ["#b3261e", "fallback"],
    fault: ["#8e24aa", "fault"],
    injected: ["#5e35b1", "injected"],
    rejected: ["#757575", "rejected"],
    rejoined: ["#00838f", "rejoined"],
    disconnection: ["#e53935", "disconnection"],
    end: ["#1d1d1f", "end"],
  };
  function describe(e) {
    const who = e.agent !== undefined ? `agent ${e.agent}` : "";
    switch (e.kind) {
      case "link_deactivated": return `${who} deactivated its link to ${e.other}`;
      case "link_reactivated": return `${who} reactivated its link to ${e.other}`;
      case "fallback": return `${who}: no safe input (fallback)`;
      case "fault": {
        const f = e.fault || {};
        return `${who}: ${f.kind} (${f.detected_by}) -> ${f.action}`;
      }
      case "injected": return `${who}: ${e.fault} injected`;
      case "rejected": return `${who}: ${e.count} message(s) rejected`;
      case "rejoined": return `${who} rejoined`;
      case "disconnection": {
        const l = e.link || {};
        return `G_n split: link ${(l.agents || []).join("-")} crossed ${l.crossed}`;
      }
      case "end": return `run ended: ${e.outcome}`;
      default: return `${e.kind} ${who}`;
    }
  }
  const events = D.events.filter((e) => typeof e.step === "number");
  const disconnection = events.find((e) => e.kind === "disconnection") || null;
  const eventsAt = new Map();
  for (const e of events) {
    if (!eventsAt.has(e.step)) eventsAt.set(e.step, []);
    eventsAt.get(e.step).push(e);
  }

  // ---- the scene's projection: world metres to CSS pixels of the canvas ----
  const scene = $("scene");
  const ctx = scene.getContext("2d");
  let view = { scale: 1, x0: 0, y0: 0 };
  const bounds = (() => {
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    const add = (x, y, r) => {
      if (!Number.isFinite(x) || !Number.isFinite(y)) return;
      lo = [Math.min(lo[0], x - r), Math.min(lo[1], y - r)];
      hi = [Math.max(hi[0], x + r), Math.max(hi[1], y + r)];
    };
    for (let i = 0; i < N; i++) for (let t = 0; t < T; t++) add(X[i][t], Y[i][t], 0.3);
    for (const p of D.path) add(p[0], p[1], 0.3);
    // obstacles within reach of the flock's extent only (a corridor's far walls stay out)
    const [l0, h0] = [lo.slice(), hi.slice()];
    for (const [x, y, r] of D.obstacles) {
      if (x + r > l0[0] - 1 && x - r < h0[0] + 1 && y + r > l0[1] - 1 && y - r < h0[1] + 1) add(x, y, r);
    }
    return { lo, hi };
  })();
  function layout() {
    const dpr = window.devicePixelRatio || 1;
    const w = scene.clientWidth, h = scene.clientHeight;
    scene.width = Math.round(w * dpr);
    scene.height = Math.round(h * dpr);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const pad = 24;
    const bw = Math.max(bounds.hi[0] - bounds.lo[0], 1e-3), bh = Math.max(bounds.hi[1] - bounds.lo[1], 1e-3);
    const scale = Math.min((w - 2 * pad) / bw, (h - 2 * pad) / bh);
    view = {
      scale,
      x0: (w - scale * (bounds.lo[0] + bounds.hi[0])) / 2,
      y0: (h + scale * (bounds.lo[1] + bounds.hi[1])) / 2,
    };
    const r = scene.getBoundingClientRect();
    document.body.dataset.viewport = `${window.innerWidth}x${window.innerHeight}`;
    // the projection in CSS pixels of the page, for a test that reads the DOM only
    document.body.dataset.projection = JSON.stringify({
      scale, x0: r.left + view.x0, y0: r.top + view.y0,
    });
    for (const c of ["timeline", "fiedlerChart", "inputChart"]) sizeChart($(c));
    drawCharts();
  }
  const px = (x) => view.x0 + view.scale * x;
  const py = (y) => view.y0 - view.scale * y;

  // ---- state and controls ----
  let frame = 0, playing = false, last = 0, carry = 0;
  const slider = $("slider");
  slider.max = String(Math.max(T - 1, 0));
  const opt = { trails: true, trail: 300, ids: true, range: false, sight: false };
  const bind = (id, key, get) => $(id).addEventListener("change", (e) => { opt[key] = get(e.target); draw(); });
  bind("showTrails", "trails", (el) => el.checked);
  bind("trailLength", "trail", (el) => Number(el.value));
  bind("showIds", "ids", (el) => el.checked);
  bind("showRange", "range", (el) => el.checked);
  bind("showSight", "sight", (el) => el.checked);

  function go(t, fromHash) {
    frame = Math.max(0, Math.min(T - 1, t | 0));
    slider.value = String(frame);
    if (!fromHash && T > 0) history.replaceState(null, "", `#step=${D.steps[frame]}`);
    draw();
  }
  function setPlaying(p) {
    playing = p && T > 1;
    $("play").textContent = playing ? "Pause" : "Play";
    if (playing) {
      if (frame >= T - 1) go(0);
      last = performance.now();
      carry = 0;
      requestAnimationFrame(tick);
    }
  }
  function tick(now) {
    if (!playing) return;
    carry += ((now - last) / 1000) * Number($("speed").value);
    last = now;
    const n = Math.floor(carry);
    if (n > 0) {
      carry -= n;
      go(frame + n);
      if (frame >= T - 1) return setPlaying(false);
    }
    requestAnimationFrame(tick);
  }
  $("play").addEventListener("click", () => setPlaying(!playing));
  $("back").addEventListener("click", () => go(frame - 1));
  $("next").addEventListener("click", () => go(frame + 1));
  slider.addEventListener("input", () => go(Number(slider.value)));
  window.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLSelectElement) return;
    const big = e.shiftKey ? 10 : 1;
    if (e.key === "ArrowRight") go(frame + big);
    else if (e.key === "ArrowLeft") go(frame - big);
    else if (e.key === "Home") go(0);
    else if (e.key === "End") go(T - 1);
    else if (e.key === " ") setPlaying(!playing);
    else return;
    e.preventDefault();
  });
  function fromHash() {
    const m = /(?:^#|&)step=(\d+)/.exec(location.hash);
    return m ? frameAt(Number(m[1])) : 0;
  }
  window.addEventListener("hashchange", () => go(fromHash(), true));

  // ---- drawing one frame ----
  function segments(list, t, style, width, dash) {
    const pairs = list[t];
    if (!pairs || pairs.length === 0) return;
    ctx.beginPath();
    for (let k = 0; k < pairs.length; k += 2) {
      const a = pairs[k] - 1, b = pairs[k + 1] - 1;
      ctx.moveTo(px(X[a][t]), py(Y[a][t]));
      ctx.lineTo(px(X[b][t]), py(Y[b][t]));
    }
    ctx.strokeStyle = style;
    ctx.lineWidth = width;
    ctx.setLineDash(dash);
    ctx.stroke();
    ctx.setLineDash([]);
  }
  // a body's heading, a black tick to 2.2 dot radii, and its velocity, purple, as the
  // displacement over 10 steps at it
  function drawBody(i, t, cx, cy, r) {
    const th = HD[i][t], vx = VX[i][t], vy = VY[i][t];
    if (Number.isNaN(th)) return;
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(cx, cy);
    ctx.lineTo(cx + 2.2 * r * Math.cos(th), cy - 2.2 * r * Math.sin(th));
    ctx.strokeStyle = "#111111";
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(cx, cy);
    ctx.lineTo(px(X[i][t] + 10 * vx), py(Y[i][t] + 10 * vy));
    ctx.strokeStyle = "#9a1ab3";
    ctx.stroke();
  }
  // the body's radius D_c / 2, kept between 4 and 9 px to stay visible and apart
  const radius = () => Math.max(4, Math.min(9, (view.scale * D.d_c) / 2));
  function draw() {
    const w = scene.clientWidth, h = scene.clientHeight;
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, w, h);
    if (T === 0) return;
    const t = frame, s = view.scale;
    // the leader's path and its target
    ctx.beginPath();
    D.path.forEach((p, k) => (k ? ctx.lineTo(px(p[0]), py(p[1])) : ctx.moveTo(px(p[0]), py(p[1]))));
    ctx.strokeStyle = "#9aa4b5";
    ctx.lineWidth = 1;
    ctx.setLineDash([6, 4]);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.strokeStyle = "#1b7a36";
    ctx.strokeRect(px(D.target[0]) - 5, py(D.target[1]) - 5, 10, 10);
    // obstacles
    ctx.fillStyle = "#c9ccd3";
    for (const [x, y, r] of D.obstacles) {
      const cx = px(x), cy = py(y), cr = Math.max(r * s, 1);
      if (cx + cr < 0 || cx - cr > w || cy + cr < 0 || cy - cr > h) continue;
      ctx.beginPath();
      ctx.arc(cx, cy, cr, 0, 2 * Math.PI);
      ctx.fill();
    }
    // trails
    if (opt.trails) {
      const from = opt.trail > 0 ? Math.max(0, t - opt.trail) : 0;
      ctx.lineWidth = 1.2;
      for (let i = 0; i < N; i++) {
        ctx.beginPath();
        let pen = false;
        for (let k = from; k <= t; k++) {
          const x = X[i][k], y = Y[i][k];
          if (Number.isNaN(x)) { pen = false; continue; }
          if (pen) ctx.lineTo(px(x), py(y)); else ctx.moveTo(px(x), py(y));
          pen = true;
        }
        ctx.strokeStyle = css(i + 1, 0.35);
        ctx.stroke();
      }
    }
    if (opt.range) {
      ctx.strokeStyle = "rgba(60,90,160,0.25)";
      ctx.lineWidth = 1;
      for (let i = 0; i < N; i++) {
        if (Number.isNaN(X[i][t])) continue;
        ctx.beginPath();
        ctx.arc(px(X[i][t]), py(Y[i][t]), D.d_s * s, 0, 2 * Math.PI);
        ctx.stroke();
      }
    }
    if (opt.sight) segments(D.sight, t, "rgba(60,90,160,0.45)", 1, [2, 3]);
    segments(D.links, t, "#4a5a78", 2, []);
    segments(D.inactive, t, "#d9822b", 2, [6, 4]);
    if (disconnection && disconnection.step === D.steps[t] && disconnection.link) {
      const [a, b] = disconnection.link.agents.map((id) => id - 1);
      if (a >= 0 && b >= 0 && a < N && b < N) {
        ctx.beginPath();
        ctx.moveTo(px(X[a][t]), py(Y[a][t]));
        ctx.lineTo(px(X[b][t]), py(Y[b][t]));
        ctx.strokeStyle = "#e53935";
        ctx.lineWidth = 3;
        ctx.setLineDash([3, 4]);
        ctx.stroke();
        ctx.setLineDash([]);
        const mx = (px(X[a][t]) + px(X[b][t])) / 2, my = (py(Y[a][t]) + py(Y[b][t])) / 2;
        ctx.fillStyle = "#e53935";
        ctx.font = "bold 12px system-ui, sans-serif";
        ctx.fillText(`broke: ${disconnection.link.crossed}`, mx + 6, my - 6);
      }
    }
    // events of the last few steps, as rings on their agents
    const marked = new Map();
    for (let k = Math.max(0, t - 8); k <= t; k++) {
      for (const e of eventsAt.get(D.steps[k]) || []) {
        if (e.agent !== undefined && e.kind !== "end") marked.set(e.agent, e);
      }
    }
    const r = radius();
    for (let i = 0; i < N; i++) {
      const x = X[i][t];
      if (Number.isNaN(x)) continue;
      const cx = px(x), cy = py(Y[i][t]), id = i + 1;
      const e = marked.get(id);
      if (e) {
        ctx.beginPath();
        ctx.arc(cx, cy, r + 5, 0, 2 * Math.PI);
        ctx.strokeStyle = (KINDS[e.kind] || ["#000"])[0];
        ctx.lineWidth = 2.5;
        ctx.stroke();
      }
      ctx.fillStyle = css(id);
      ctx.beginPath();
      if (id === D.leader) {
        ctx.rect(cx - r * 1.2, cy - r * 1.2, r * 2.4, r * 2.4);
      } else {
        ctx.arc(cx, cy, r, 0, 2 * Math.PI);
      }
      ctx.fill();
      const st = D.statuses[D.status[i][t]];
      if (st === "fallback" || st === "frozen" || st === "iteration_limit") {
        ctx.strokeStyle = st === "iteration_limit" ? "#d9822b" : "#b3261e";
        ctx.lineWidth = 2;
        ctx.stroke();
      }
      if (B) drawBody(i, t, cx, cy, r);
    }
    if (opt.ids) {
      ctx.font = "11px system-ui, sans-serif";
      ctx.fillStyle = "#1d1d1f";
      for (let i = 0; i < N; i++) {
        if (Number.isNaN(X[i][t])) continue;
        ctx.fillText(String(i + 1), px(X[i][t]) + r + 2, py(Y[i][t]) - r - 1);
      }
    }
    scaleBar(h);
    drawText(t);
    drawCursor();
    document.body.dataset.step = String(D.steps[t]);
    if (document.body.dataset.firstFrameMs === undefined) {
      document.body.dataset.firstFrameMs = performance.now().toFixed(1);
    }
  }

  // a bar of a round length in metres, bottom left
  function scaleBar(h) {
    const m = [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50].find((v) => v * view.scale >= 60) || 100;
    const len = m * view.scale;
    ctx.fillStyle = "#1d1d1f";
    ctx.fillRect(12, h - 14, len, 2);
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillText(`${m} m`, 12, h - 18);
  }

  // ---- text beside the scene ----
  function drawText(t) {
    const k = D.steps[t];
    $("stepLabel").textContent = `step ${k} (${t + 1} of ${T})  Fiedler ${D.fiedler[t].toFixed(4)}`;
    const here = $("here");
    here.replaceChildren();
    for (const e of eventsAt.get(k) || []) {
      const li = document.createElement("li");
      li.innerHTML = `<span class="swatch" style="background:${(KINDS[e.kind] || ["#000"])[0]}"></span>`;
      li.append(describe(e));
      here.append(li);
    }
    if (!here.childElementCount) here.textContent = "(no event)";
    for (const li of eventItems) li.classList.toggle("current", Number(li.dataset.step) === k);
  }
  const eventItems = [];
  (function listEvents() {
    const list = $("eventList");
    for (const e of events) {
      const li = document.createElement("li");
      li.dataset.step = String(e.step);
      li.innerHTML = `<span class="swatch" style="background:${(KINDS[e.kind] || ["#000"])[0]}"></span>`;
      li.append(`k=${e.step}: ${describe(e)}`);
      li.addEventListener("click", () => { setPlaying(false); go(frameAt(e.step)); });
      list.append(li);
      eventItems.push(li);
    }
    if (!events.length) list.textContent = "(none)";
  })();

  // ---- charts: drawn once per layout, the cursor each frame ----
  const charts = {};
  function sizeChart(c) {
    const dpr = window.devicePixelRatio || 1;
    c.width = Math.round(c.clientWidth * dpr);
    c.height = Math.round(c.clientHeight * dpr);
  }
  const chartX = (c, t) => 4 + ((c.clientWidth - 8) * t) / Math.max(T - 1, 1);
  function chart(id, series, label) {
    const c = $(id), g = c.getContext("2d"), dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth, h = c.clientHeight;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    let max = 0;
    for (const s of series) for (const v of s.values) if (Number.isFinite(v)) max = Math.max(max, v);
    max = max > 0 ? max * 1.05 : 1;
    const y = (v) => h - 3 - ((h - 14) * v) / max;
    for (const s of series) {
      g.beginPath();
      let pen = false;
      s.values.forEach((v, t) => {
        if (!Number.isFinite(v)) { pen = false; return; }
        if (pen) g.lineTo(chartX(c, t), y(v)); else g.moveTo(chartX(c, t), y(v));
        pen = true;
      });
      g.strokeStyle = s.colour;
      g.lineWidth = s.width;
      g.stroke();
    }
    g.fillStyle = "#444";
    g.font = "11px system-ui, sans-serif";
    g.fillText(`${label} (max ${(max / 1.05).toPrecision(3)})`, 6, 11);
    charts[id] = snapshot(c);
  }
  // a copy of a chart's pixels, put back under each frame's cursor
  function snapshot(c) {
    const copy = document.createElement("canvas");
    copy.width = c.width;
    copy.height = c.height;
    copy.getContext("2d").drawImage(c, 0, 0);
    return copy;
  }
  function drawCharts() {
    if (T === 0) return;
    chart("fiedlerChart", [{ values: D.fiedler, colour: "#2f5fb3", width: 1.5 }], "Fiedler value of L_n");
    chart("inputChart", U.map((values, i) => ({
      values, colour: css(i + 1, i + 1 === D.leader ? 1 : 0.7), width: i + 1 === D.leader ? 2 : 1,
    })), "|u_i| per agent (m/step)");
    const c = $("timeline"), g = c.getContext("2d"), dpr = window.devicePixelRatio || 1;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = "#f0f1f4";
    g.fillRect(0, 0, c.clientWidth, c.clientHeight);
    for (const e of events) {
      g.fillStyle = (KINDS[e.kind] || ["#000"])[0];
      const big = e.kind === "disconnection" || e.kind === "end" || e.kind === "fault";
      g.fillRect(chartX(c, frameAt(e.step)) - (big ? 1.5 : 0.75), big ? 0 : 4, big ? 3 : 1.5, c.clientHeight - (big ? 0 : 8));
    }
    charts.timeline = snapshot(c);
  }
  function drawCursor() {
    for (const id of ["timeline", "fiedlerChart", "inputChart"]) {
      const c = $(id), g = c.getContext("2d");
      if (!charts[id]) continue;
      g.save();
      g.setTransform(1, 0, 0, 1, 0, 0);
      g.clearRect(0, 0, c.width, c.height);
      g.drawImage(charts[id], 0, 0);
      g.restore();
      g.fillStyle = "rgba(229,57,53,0.85)";
      g.fillRect(chartX(c, frame) - 0.75, 0, 1.5, c.clientHeight);
    }
  }
  for (const id of ["timeline", "fiedlerChart", "inputChart"]) {
    $(id).addEventListener("click", (e) => {
      const c = $(id), x = e.offsetX;
      go(Math.round(((x - 4) * Math.max(T - 1, 1)) / (c.clientWidth - 8)));
    });
  }

  // ---- hover: the agent under the mouse ----
  const tip = $("tip");
  scene.addEventListener("mousemove", (e) => {
    const t = frame;
    let best = -1, bestD = 12 + radius();
    for (let i = 0; i < N; i++) {
      const d = Math.hypot(px(X[i][t]) - e.offsetX, py(Y[i][t]) - e.offsetY);
      if (d < bestD) { best = i; bestD = d; }
    }
    if (best < 0) { tip.hidden = true; return; }
    const id = best + 1, k = D.steps[t];
    const st = D.statuses[D.status[best][t]];
    const lines = [
      `agent ${id}${id === D.leader ? " (leader)" : ""}, step ${k}`,
      `x = (${X[best][t].toFixed(4)}, ${Y[best][t].toFixed(4)}) m`,
      `u = (${UX[best][t].toFixed(5)}, ${UY[best][t].toFixed(5)}), |u| = ${U[best][t].toFixed(5)} m`,
      `status: ${st}`,
    ];
    if (B && !Number.isNaN(HD[best][t])) {
      const v = Math.hypot(VX[best][t], VY[best][t]);
      lines.push(`${B.model}: heading ${HD[best][t].toFixed(4)} rad, |v| = ${v.toFixed(5)} m per step`);
    }
    const w = D.weights && D.weights[`${k}:${id}`];
    if (w) {
      const parts = [];
      for (let j = 0; j < w.length; j += 2) parts.push(`w_${id},${w[j]} = ${w[j + 1].toFixed(3)}`);
      lines.push(parts.length ? parts.join("\n") : "no active link");
    }
    for (const ev of eventsAt.get(k) || []) if (ev.agent === id) lines.push(describe(ev));
    tip.textContent = lines.join("\n");
    tip.hidden = false;
    tip.style.left = `${Math.min(e.offsetX + 14, scene.clientWidth - tip.offsetWidth - 4)}px`;
    tip.style.top = `${Math.max(4, e.offsetY - tip.offsetHeight - 8)}px`;
  });
  scene.addEventListener("mouseleave", () => { tip.hidden = true; });

  // ---- the page's header, legend and disconnection box ----
  $("title").textContent = `tether: ${D.name}`;
  // the flags that change the run beside the name; the whole command line on hover (its
  // paths are the machine's)
  const shown = [];
  D.command.forEach((a, k) => {
    const flag = ["--set", "--update", "--controller", "--mode", "--on-fault", "--kill", "--stall", "--corrupt", "--chaos"];
    if (flag.includes(a) && k + 1 < D.command.length) shown.push(`${a} ${D.command[k + 1]}`);
    else if (flag.some((f) => a.startsWith(`${f}=`))) shown.push(a);
  });
  $("command").textContent = shown.join(" ");
  $("command").title = D.command.join(" ");
  const outcome = D.summary && D.summary.outcome;
  if (outcome) {
    $("outcome").textContent = `${outcome} at step ${D.summary.steps}`;
    $("outcome").className = outcome === "reached" ? "good" : "bad";
  }
  $("legend").innerHTML =
    `<span><span class="swatch" style="background:#141414"></span>leader ${D.leader}</span>` +
    '<span><span class="swatch" style="background:#4a5a78"></span>active link (G<sub>&sigma;</sub>)</span>' +
    '<span><span class="swatch" style="background:#d9822b"></span>deactivated link (dashed)</span>' +
    '<span><span class="swatch" style="background:#c9ccd3"></span>obstacle</span>' +
    '<span>red ring: fallback / frozen</span>' +
    (B ? ' <span>black tick: heading; purple: velocity &times; 10 steps</span>' : "");
  if (disconnection) {
    const box = $("disconnection"), l = disconnection.link || {};
    const agents = (disconnection.agents || []).map((a) => `agent ${a.id}: ${a.status}, bound by ${a.binding}`);
    const lines = [
      `G_n split at step ${disconnection.step} into ${(disconnection.components || []).map((c) => `{${c.join(",")}}`).join(" ")}`,
      `link ${(l.agents || []).join("-")} crossed ${l.crossed}: distance ${Number(l.distance).toFixed(4)} m, line-of-sight clearance ${Number(l.los_clearance).toFixed(3)} m`,
      ...agents,
    ];
    box.innerHTML = '<h2>Disconnection <a href="#" id="goSplit">(go)</a></h2>';
    for (const s of lines) {
      const div = document.createElement("div");
      div.textContent = s;
      box.append(div);
    }
    box.hidden = false;
    $("goSplit").addEventListener("click", (e) => { e.preventDefault(); go(frameAt(disconnection.step)); });
  }

  window.tetherView = {
    project: (x, y) => {
      const r = scene.getBoundingClientRect();
      return [r.left + px(x), r.top + py(y)];
    },
    colour: (id) => RGB[id].slice(),
    go: (k) => go(frameAt(k)),
  };
  document.body.dataset.colours = JSON.stringify(RGB.slice(1));
  window.addEventListener("resize", () => { layout(); draw(); });
  layout();
  go(fromHash(), true);
  // `#...&bench=M`: draw M frames from the one shown and note the mean time of one
  const bench = /(?:^#|&)bench=(\d+)/.exec(location.hash);
  if (bench && T > 0) {
    const m = Number(bench[1]), start = frame, t0 = performance.now();
    for (let k = 0; k < m; k++) go((start + k) % T, true);
    document.body.dataset.frameMs = ((performance.now() - t0) / Math.max(m, 1)).toFixed(3);
    go(start, true);
  }
})();
