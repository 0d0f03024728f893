// symspiral editors: the browser view.  The Python model (symspiral.editors.widgets) holds the curve and
// solves; this module only draws the model's `scene` in SVG and turns mouse drags into edits of the
// model's input traits.  A drag sends at most one edit per animation frame (the latest position wins),
// at most two edits are in the kernel at once (the rest wait, latest wins again), and a scene that
// arrives is drawn on the next animation frame, so a fast drag never queues work anywhere.

const SVGNS = "http://www.w3.org/2000/svg";

// A scene's point list as a flat Float64Array x0 y0 x1 y1 … (NaN: a break in a polyline), from the
// model's float64 bytes or from a plain array of [x, y] / null.
function F(v) {
  if (!v) return new Float64Array(0);
  if (Array.isArray(v)) {
    const a = new Float64Array(2 * v.length);
    v.forEach((p, i) => { a[2 * i] = p ? p[0] : NaN; a[2 * i + 1] = p ? p[1] : NaN; });
    return a;
  }
  const buf = v.buffer ? v : new DataView(v);
  if (buf.byteOffset % 8 === 0) return new Float64Array(buf.buffer, buf.byteOffset, buf.byteLength / 8);
  return new Float64Array(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength));
}

// The same as a list of [x, y] or null (for handles: a few points).
function XY(v) {
  const a = F(v), out = new Array(a.length / 2);
  for (let i = 0; i < out.length; i++) {
    const x = a[2 * i], y = a[2 * i + 1];
    out[i] = isFinite(x) && isFinite(y) ? [x, y] : null;
  }
  return out;
}

function svg(tag, attrs = {}, parent = null) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// Run `cb` once on the next animation frame (or after 50 ms where frames do not come, e.g. a hidden tab).
function nextFrame(cb) {
  let done = false;
  const run = () => { if (!done) { done = true; clearTimeout(timer); cb(); } };
  const timer = setTimeout(run, 50);
  requestAnimationFrame(run);
  return { cancel() { done = true; clearTimeout(timer); } };
}

function stats() {
  // read by the browser tests: frame (redraw) times, draw durations, edit round trips, mouse-up, last answer,
  // edits in flight (all editors)
  if (!window.symspiralStats) {
    window.symspiralStats = { frames: [], draws: [], rtts: [], lastAnswer: 0, lastUp: 0, lastDraw: 0, moves: 0, inflight: 0 };
  }
  return window.symspiralStats;
}

function keep(list, v, cap = 5000) { if (list.length >= cap) list.splice(0, list.length - cap + 1); list.push(v); }

// A panel: an SVG with a world -> screen transform fitted to given bounds.
class Panel {
  constructor(parent, { width, height, title, equal = true, xlabel = "", ylabel = "" }) {
    this.w = width;
    this.h = height;
    this.equal = equal;
    this.root = svg("svg", { width, height, class: "ss-panel", viewBox: `0 0 ${width} ${height}` }, parent);
    svg("rect", { x: 0, y: 0, width, height, class: "ss-frame" }, this.root);
    this.g = svg("g", {}, this.root);
    this.top = svg("g", {}, this.root);
    this.title = svg("text", { x: 8, y: 16, class: "ss-title" }, this.root);
    this.title.textContent = title || "";
    if (xlabel) svg("text", { x: width - 8, y: height - 6, class: "ss-axis", "text-anchor": "end" }, this.root).textContent = xlabel;
    if (ylabel) svg("text", { x: 8, y: 32, class: "ss-axis" }, this.root).textContent = ylabel;
    this.paths = {};
    this.drags = {}; // handle set name -> onDrag(i, xy, phase), phase "move" | "end"
    this.fit([new Float64Array([0, 0, 1, 1])]);
  }
  // fit the view to flat point arrays (F)
  fit(arrays, pad = 0.08) {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const a of arrays) {
      for (let i = 0; i + 1 < a.length; i += 2) {
        const x = a[i], y = a[i + 1];
        if (!isFinite(x) || !isFinite(y)) continue;
        if (x < x0) x0 = x; if (x > x1) x1 = x;
        if (y < y0) y0 = y; if (y > y1) y1 = y;
      }
    }
    if (!isFinite(x0)) { x0 = 0; y0 = 0; x1 = 1; y1 = 1; }
    let dx = Math.max(x1 - x0, 1e-9), dy = Math.max(y1 - y0, 1e-9);
    if (!this.equal) { if (dy < 1e-6 * dx) dy = Math.max(1e-9, 0.1 * Math.abs(y0) || 1); }
    const m = 24; // pixels of margin
    let sx = (this.w - 2 * m) / (dx * (1 + 2 * pad)), sy = (this.h - 2 * m - 14) / (dy * (1 + 2 * pad));
    if (this.equal) { sx = sy = Math.min(sx, sy); }
    this.sx = sx; this.sy = sy;
    this.cx = 0.5 * (x0 + x1); this.cy = 0.5 * (y0 + y1);
  }
  X(x) { return this.w / 2 + (x - this.cx) * this.sx; }
  Y(y) { return this.h / 2 + 7 - (y - this.cy) * this.sy; }
  world(px, py) { return [this.cx + (px - this.w / 2) / this.sx, this.cy - (py - this.h / 2 - 7) / this.sy]; }
  pointer(ev) {
    const r = this.root.getBoundingClientRect();
    return this.world((ev.clientX - r.left) * this.w / r.width, (ev.clientY - r.top) * this.h / r.height);
  }
  // a polyline through a flat point array; NaN points break it
  line(name, a, cls) {
    const ox = this.w / 2 - this.cx * this.sx, oy = this.h / 2 + 7 + this.cy * this.sy, sx = this.sx, sy = this.sy;
    const parts = [];
    let pen = false;
    for (let i = 0; i + 1 < a.length; i += 2) {
      const X = ox + a[i] * sx, Y = oy - a[i + 1] * sy;
      if (!(Math.abs(X) <= 1e5 && Math.abs(Y) <= 1e5)) { pen = false; continue; } // NaN too
      parts.push((pen ? "L" : "M") + (Math.round(X * 10) / 10) + " " + (Math.round(Y * 10) / 10));
      pen = true;
    }
    let e = this.paths[name];
    if (!e) e = this.paths[name] = svg("path", { class: cls }, this.g);
    e.setAttribute("d", parts.join(""));
    return e;
  }
  // cubic Bezier pieces (control points in groups of 4, flat)
  bezier(name, a, cls) {
    let d = "";
    for (let i = 0; i + 7 < a.length; i += 6) {
      if (i === 0) d += `M${this.X(a[0])} ${this.Y(a[1])}`;
      d += `C${this.X(a[i + 2])} ${this.Y(a[i + 3])} ${this.X(a[i + 4])} ${this.Y(a[i + 5])} ${this.X(a[i + 6])} ${this.Y(a[i + 7])}`;
    }
    let e = this.paths[name];
    if (!e) e = this.paths[name] = svg("path", { class: cls }, this.g);
    e.setAttribute("d", d);
    return e;
  }
  // handles: circles kept in `this.top`, `data-handle="name:i"`; dragged through `this.drags[name]`
  // (one pointer handler per editor serves every panel: `dragging` below)
  handles(name, pts, cls, r = 6, labels = null) {
    let list = this.paths[name];
    if (!list) list = this.paths[name] = [];
    while (list.length > pts.length) list.pop().remove();
    while (list.length < pts.length) list.push(svg("circle", { r, class: cls, "data-handle": `${name}:${list.length}` }, this.top));
    pts.forEach((p, i) => {
      if (!p || !isFinite(p[0]) || !isFinite(p[1])) { list[i].setAttribute("visibility", "hidden"); return; }
      list[i].setAttribute("visibility", "visible");
      this._place(list[i], p);
      if (labels) list[i].setAttribute("data-label", labels[i]);
    });
    return list;
  }
  _place(c, xy) { c.setAttribute("cx", this.X(xy[0]).toFixed(2)); c.setAttribute("cy", this.Y(xy[1]).toFixed(2)); }
  label(name, xy, text, cls = "ss-label") {
    let e = this.paths[name];
    if (!e) e = this.paths[name] = svg("text", { class: cls }, this.top);
    if (!xy) { e.textContent = ""; return; }
    e.setAttribute("x", (this.X(xy[0]) + 7).toFixed(1));
    e.setAttribute("y", (this.Y(xy[1]) - 7).toFixed(1));
    e.textContent = text;
  }
}

// One pointer handler for all of an editor's panels.  Pointer-down on a handle circle whose set has a
// drag callback (`panel.drags[name]`) starts a drag; each move places the circle at once and, once per
// animation frame, calls the callback with the latest position ("move"); pointer-up calls it with
// "end" at once.  The pointer is captured, so a handle can be dragged past the panel's edge.
function dragging(el, panels) {
  let active = null, latest = null, frame = null;
  const flush = () => {
    frame = null;
    if (active && latest) { const xy = latest; latest = null; active.onDrag(active.i, xy, "move"); }
  };
  el.addEventListener("pointerdown", ev => {
    const c = ev.target instanceof Element ? ev.target.closest("circle[data-handle]") : null;
    const panel = c && panels.find(p => p.root.contains(c));
    if (!panel) return;
    const [name, idx] = c.getAttribute("data-handle").split(":");
    const onDrag = panel.drags[name];
    if (!onDrag) return;
    ev.preventDefault();
    try { c.setPointerCapture(ev.pointerId); } catch (e) { /* a synthetic pointer: the events still bubble here */ }
    active = { panel, c, i: Number(idx), onDrag, id: ev.pointerId };
  });
  el.addEventListener("pointermove", ev => {
    if (!active || ev.pointerId !== active.id) return;
    stats().moves += 1;
    latest = active.panel.pointer(ev);
    active.panel._place(active.c, latest);
    if (!frame) frame = nextFrame(flush);
  });
  const up = ev => {
    if (!active || ev.pointerId !== active.id) return;
    stats().lastUp = performance.now();
    if (frame) { frame.cancel(); frame = null; }
    const a = active;
    active = null; latest = null;
    try { a.c.releasePointerCapture(ev.pointerId); } catch (e) { /* not captured */ }
    a.onDrag(a.i, a.panel.pointer(ev), "end");
  };
  el.addEventListener("pointerup", up);
  el.addEventListener("pointercancel", up);
}

// Edits go to the model as custom messages `{type: "edit", seq, values: {trait: value, ...}}`, not as
// trait syncs: ipywidgets holds a trait sync back until the kernel has finished the previous one (and
// merges what waits), which allows one edit per round trip.  Here up to MAX_INFLIGHT edits are in the
// kernel at once, so one edit's trip through the server overlaps the next one's solve; beyond that only
// the latest edit waits (latest wins), and goes when the model answers one (its `answered` trait is the
// `seq` of the last edit handled).  The edit of a mouse-up (`final`) goes at once: waiting would add a
// round trip to the time until the final curve.
const MAX_INFLIGHT = 2;
// (`window.symspiralMaxInflight` overrides it: the benchmark compares depths side by side)
const maxInflight = () => window.symspiralMaxInflight || MAX_INFLIGHT;
function channel(model) {
  let seq = model.get("answered") || 0, done = seq, pending = null;
  const sentAt = new Map();
  const st = stats();
  const count = () => { const n = seq - done + (pending ? 1 : 0); st.inflight += n - ch.n; ch.n = n; };
  const ch = {
    n: 0,
    send(values, final = false) {
      if (seq - done >= maxInflight() && !final) { pending = values; count(); return; }
      pending = null;
      seq += 1;
      sentAt.set(seq, performance.now());
      count();
      model.send({ type: "edit", seq, values });
    },
    get busy() { return seq > done || pending !== null; },
  };
  model.on("change:answered", () => {
    const a = model.get("answered") || 0;
    for (const [k, t0] of sentAt) if (k <= a) { keep(st.rtts, performance.now() - t0); sentAt.delete(k); }
    done = Math.max(done, a);
    if (done > seq) seq = done; // answered for another view of the same model
    count();
    if (pending && seq - done < maxInflight()) { const p = pending; pending = null; ch.send(p); }
  });
  return ch;
}

// Redraw on the next animation frame after a scene arrives (several arrivals, one redraw), timed.
function redrawer(draw) {
  let frame = null;
  const run = () => {
    frame = null;
    const t0 = performance.now();
    draw();
    const t1 = performance.now();
    const st = stats();
    keep(st.frames, t1); keep(st.draws, t1 - t0);
    st.lastDraw = t1;
  };
  return {
    soon() { if (!frame) frame = nextFrame(run); },
    now() { if (frame) { frame.cancel(); frame = null; } run(); },
  };
}

function statusLine(el, model) {
  const s = document.createElement("div");
  s.className = "ss-status";
  el.appendChild(s);
  const upd = () => {
    const err = model.get("error");
    s.textContent = err ? err : model.get("status");
    s.classList.toggle("ss-error", !!err);
  };
  model.on("change:error", upd);
  model.on("change:status", upd);
  upd();
  return s;
}

// The view follows the model: a scene that arrives is drawn on the next frame; once the model has
// answered every edit in flight, `reset()` takes the model's inputs as the view's, the view refits
// if a drag ended since (`view.dragEnded()`), and redraws.  Also fits and draws the first scene.
function follow(model, ch, rd, { reset, refit }) {
  let ended = false;
  model.on("change:scene", () => { stats().lastAnswer = performance.now(); rd.soon(); });
  model.on("change:answered", () => {
    if (ch.busy) return;
    reset();
    if (ended) { ended = false; refit(); }
    rd.soon();
  });
  refit();
  rd.now();
  return { dragEnded() { ended = true; } };
}

const copy = pts => pts.map(p => p.slice());

// ------------------------------------------------------------------------------- PH cubic
function phCubic(el, model) {
  const row = document.createElement("div"); row.className = "ss-row"; el.appendChild(row);
  const P = new Panel(row, { width: 520, height: 420, title: "cubic PH curve: drag P0, V, P3" });
  const L = new Panel(row, { width: 360, height: 420, title: "LCG", equal: false, xlabel: "log|ρ|", ylabel: "log|ρ ds/dρ|" });
  statusLine(el, model);
  const ch = channel(model);
  let local = copy(model.get("points")), view = null;
  const refit = () => { const sc = model.get("scene"); P.fit([F(local), F(sc.control), F(sc.offset)], 0.12); };
  const rd = redrawer(() => {
    const sc = model.get("scene");
    const control = F(sc.control), lcgPts = F(sc.lcg);
    P.line("comb", F(sc.comb), "ss-comb");
    P.line("combtip", F(sc.comb_tip), "ss-combtip");
    P.line("poly", control, "ss-poly");
    P.line("tri", F(local), "ss-tri");
    P.line("offset", F(sc.offset), "ss-offset");
    P.bezier("curve", control, "ss-curve");
    P.handles("h", local, "ss-handle", 7, ["P0", "V", "P3"]);
    ["P0", "V", "P3"].forEach((n, i) => P.label("lab" + i, local[i], n));
    L.fit([lcgPts, F(sc.lcg_fit)]);
    L.line("lcg", lcgPts, "ss-curve");
    L.line("fit", F(sc.lcg_fit), "ss-fit");
    L.title.textContent = sc.slope_text || "LCG";
    L.title.setAttribute("data-slope", sc.slope === null || sc.slope === undefined ? "" : String(sc.slope));
  });
  P.drags.h = (i, xy, phase) => {
    local[i] = xy;
    P.line("tri", F(local), "ss-tri");
    ch.send({ points: copy(local) }, phase === "end");
    if (phase === "end") view.dragEnded();
  };
  dragging(el, [P, L]);
  view = follow(model, ch, rd, { reset: () => { local = copy(model.get("points")); }, refit });
}

// ------------------------------------------------------------------------------- spline
function spline(el, model) {
  const row = document.createElement("div"); row.className = "ss-row"; el.appendChild(row);
  const C = new Panel(row, { width: 460, height: 400, title: "spline: drag the points" });
  const E = new Panel(row, { width: 360, height: 400, title: "evolute: drag a knot" });
  const R = new Panel(el, { width: 824, height: 230, title: "radius of curvature: drag a knot up/down, a span end sideways", equal: false, xlabel: "s", ylabel: "ρ" });
  statusLine(el, model);
  const ch = channel(model);
  let local = copy(model.get("points")), view = null;
  const refit = () => {
    const sc = model.get("scene");
    C.fit([F(local), F(sc.curve)], 0.06);
    E.fit([F(sc.evolute_knots), F(sc.evolute_view), F(sc.curve)], 0.06);
    R.fit([F(sc.knots), F(sc.radius)], 0.08);
  };
  const rd = redrawer(() => {
    const sc = model.get("scene");
    const curve = F(sc.curve), evol = F(sc.evolute);
    C.line("curve", curve, "ss-curve");
    C.line("evol", evol, "ss-evolute");
    C.handles("pts", local, "ss-handle", 6);
    E.line("curve", curve, "ss-ghost");
    E.line("evol", evol, "ss-evolute-bold");
    E.drags.ek = sc.evolute_editable ? onEvolute : null;
    E.handles("ek", XY(sc.evolute_knots), "ss-handle ss-small", 5);
    R.line("rho", F(sc.radius), "ss-curve");
    const lr = sc.length_range || [0, 1];
    R.line("zero", new Float64Array([lr[0], 0, lr[1], 0]), "ss-axisline");
    R.handles("knots", XY(sc.knots), "ss-handle ss-small", 5);
    R.handles("bounds", XY(sc.bounds), "ss-bound", 5);
    const slopes = sc.span_slopes || [], mids = XY(sc.span_mid);
    mids.forEach((p, i) => R.label("sl" + i, p, slopes[i], "ss-slope"));
    for (let i = mids.length; R.paths["sl" + i]; i++) R.label("sl" + i, null, "");
  });
  let seq = 0, drag = 0, between = true;
  function action(a, phase) {
    // `drag` numbers the drags: every move of one drag edits the curve the drag started from
    if (between) { drag += 1; between = false; }
    if (phase === "end") between = true;
    a.seq = ++seq;
    a.phase = phase;
    a.drag = drag;
    ch.send({ action: a }, phase === "end");
    if (phase === "end") view.dragEnded();
  }
  C.drags.pts = (i, xy, phase) => { local[i] = xy; action({ op: "move", index: i, value: xy }, phase); };
  R.drags.knots = (i, xy, phase) => action({ op: "radius", index: i, value: xy[1] }, phase);
  R.drags.bounds = (i, xy, phase) => action({ op: "boundary", index: i + 1, value: xy[0] }, phase);
  const onEvolute = (i, xy, phase) => action({ op: "evolute", index: i, value: xy }, phase);
  dragging(el, [C, E, R]);
  view = follow(model, ch, rd, { reset: () => { local = copy(model.get("points")); }, refit });
}

// ------------------------------------------------------------------------------- PH quintic
function phQuintic(el, model) {
  const row = document.createElement("div"); row.className = "ss-row"; el.appendChild(row);
  const P = new Panel(row, { width: 520, height: 420, title: "PH quintic Hermite interpolants: drag the ends and handles" });
  const L = new Panel(row, { width: 360, height: 420, title: "LCG of the best", equal: false, xlabel: "log|ρ|", ylabel: "log|ρ ds/dρ|" });
  statusLine(el, model);
  const ch = channel(model);
  let local = copy(model.get("handles")), view = null;
  const refit = () => { const sc = model.get("scene"); P.fit([F(local), ...(sc.curves || []).map(F)], 0.06); };
  const rd = redrawer(() => {
    const sc = model.get("scene");
    (sc.curves || []).forEach((c, k) => P.line("c" + k, F(c), k === sc.best ? "ss-curve" : "ss-ghost"));
    P.line("comb", F(sc.comb), "ss-comb");
    P.line("arms", F([local[0], local[1], null, local[2], local[3]]), "ss-tri");
    P.handles("h", local, "ss-handle", 7);
    ["P0", "H0", "H1", "P1"].forEach((n, i) => P.label("lab" + i, local[i], n));
    const lcgPts = F(sc.lcg);
    L.fit([lcgPts]);
    L.line("lcg", lcgPts, "ss-curve");
    L.title.textContent = sc.slope_text || "LCG";
  });
  P.drags.h = (i, xy, phase) => {
    // an end point carries its tangent handle
    if (i === 0 || i === 3) { const j = i === 0 ? 1 : 2; local[j] = [local[j][0] + xy[0] - local[i][0], local[j][1] + xy[1] - local[i][1]]; }
    local[i] = xy;
    P.handles("h", local, "ss-handle", 7);
    const h = copy(local);
    if (phase === "end") {
      view.dragEnded();
      ch.send({ handles: h, released: (model.get("released") || 0) + 1 }, true);
    } else {
      ch.send({ handles: h });
    }
  };
  dragging(el, [P, L]);
  view = follow(model, ch, rd, { reset: () => { local = copy(model.get("handles")); }, refit });
}

const EDITORS = { ph_cubic: phCubic, spline: spline, ph_quintic: phQuintic };

function render({ model, el }) {
  el.classList.add("ss-editor");
  const kind = model.get("_editor");
  el.setAttribute("data-editor", kind);
  EDITORS[kind](el, model);
}

export default { render };
