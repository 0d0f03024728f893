// symspiral editors: the browser view.  The Python model (symspiral.editors.widgets) holds the curve and
// solves; this module only draws the model's `scene` in SVG and turns mouse drags into edits of the
// model's input traits.  Edits are coalesced: while one is being solved, only the latest pending edit
// is kept, and it is sent when the model answers (its `revision` changes), so a fast drag never
// queues work in the kernel.

const SVGNS = "http://www.w3.org/2000/svg";

// A scene's point list: float64 bytes x0 y0 x1 y1 … (NaN: a break), or a plain array of [x, y] / null.
function XY(v) {
  if (!v) return [];
  if (Array.isArray(v)) return v;
  const buf = v.buffer ? v : new DataView(v);
  const a = new Float64Array(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength));
  const out = new Array(a.length / 2);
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
    this.fit([[0, 0], [1, 1]]);
  }
  fit(pts, pad = 0.08) {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const p of pts) {
      if (!p || !isFinite(p[0]) || !isFinite(p[1])) continue;
      x0 = Math.min(x0, p[0]); x1 = Math.max(x1, p[0]);
      y0 = Math.min(y0, p[1]); y1 = Math.max(y1, p[1]);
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
  // a polyline; null (or non-finite) points break it
  line(name, pts, cls) {
    let d = "", pen = false;
    for (const p of pts || []) {
      if (!p || !isFinite(p[0]) || !isFinite(p[1])) { pen = false; continue; }
      const X = this.X(p[0]), Y = this.Y(p[1]);
      if (Math.abs(X) > 1e5 || Math.abs(Y) > 1e5) { pen = false; continue; }
      d += (pen ? "L" : "M") + X.toFixed(2) + " " + Y.toFixed(2);
      pen = true;
    }
    let e = this.paths[name];
    if (!e) e = this.paths[name] = svg("path", { class: cls }, this.g);
    e.setAttribute("d", d);
    return e;
  }
  // cubic Bezier pieces (control points in groups of 4)
  bezier(name, cp, cls) {
    let d = "";
    for (let i = 0; i + 3 < cp.length; i += 3) {
      const q = cp.slice(i, i + 4).map(p => [this.X(p[0]), this.Y(p[1])]);
      if (i === 0) d += `M${q[0][0]} ${q[0][1]}`;
      d += `C${q[1][0]} ${q[1][1]} ${q[2][0]} ${q[2][1]} ${q[3][0]} ${q[3][1]}`;
    }
    let e = this.paths[name];
    if (!e) e = this.paths[name] = svg("path", { class: cls }, this.g);
    e.setAttribute("d", d);
    return e;
  }
  // draggable handles: circles kept in `this.top`; onDrag(i, xy, phase) with phase "move" | "end"
  handles(name, pts, cls, onDrag, r = 6, labels = null) {
    let list = this.paths[name];
    if (!list) list = this.paths[name] = [];
    while (list.length > pts.length) list.pop().remove();
    while (list.length < pts.length) {
      const i = list.length;
      const c = svg("circle", { r, class: cls, "data-handle": `${name}:${i}` }, this.top);
      if (onDrag) {
        c.addEventListener("pointerdown", ev => {
          ev.preventDefault();
          c.setPointerCapture(ev.pointerId);
          const move = e2 => { const xy = this.pointer(e2); this._place(c, xy); onDrag(i, xy, "move"); };
          const up = e2 => {
            stats().lastUp = performance.now();
            c.releasePointerCapture(ev.pointerId);
            c.removeEventListener("pointermove", move);
            c.removeEventListener("pointerup", up);
            onDrag(i, this.pointer(e2), "end");
          };
          c.addEventListener("pointermove", move);
          c.addEventListener("pointerup", up);
        });
      }
      list.push(c);
    }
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

// Edit coalescing: `send({trait: value, ...})` sets the traits and saves, unless MAX_INFLIGHT edits are
// being solved; then only the latest edit waits, and goes when the model answers one (its `revision`
// changes).  Two in flight overlap one edit's trip through the server with the next one's solve, so a
// drag is not held to one frame per round trip, and the kernel never queues more than two.  An edit
// that changes nothing is dropped (the model would not answer it).
const MAX_INFLIGHT = 2;
function channel(model) {
  let inflight = 0, pending = null;
  const sent = [];
  const ch = {
    send(values) {
      if (inflight >= MAX_INFLIGHT) { pending = values; return; }
      const same = Object.entries(values).every(([k, v]) => JSON.stringify(model.get(k)) === JSON.stringify(v));
      if (same) return;
      inflight += 1; sent.push(performance.now());
      for (const [k, v] of Object.entries(values)) model.set(k, v);
      model.save_changes();
    },
    answered() {
      if (inflight > 0) { stats().rtts.push(performance.now() - sent.shift()); inflight -= 1; }
      if (pending && inflight < MAX_INFLIGHT) { const p = pending; pending = null; ch.send(p); }
    },
    get busy() { return inflight > 0 || pending !== null; },
  };
  model.on("change:revision", () => ch.answered());
  return ch;
}

function stats() {
  // frame times of scene redraws, read by the browser tests
  if (!window.symspiralStats) window.symspiralStats = { frames: [], rtts: [], lastAnswer: 0, lastUp: 0 };
  return window.symspiralStats;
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

// ------------------------------------------------------------------------------- PH cubic
function phCubic(el, model) {
  const row = document.createElement("div"); row.className = "ss-row"; el.appendChild(row);
  const P = new Panel(row, { width: 520, height: 420, title: "cubic PH curve: drag P0, V, P3" });
  const L = new Panel(row, { width: 360, height: 420, title: "LCG", equal: false, xlabel: "log|ρ|", ylabel: "log|ρ ds/dρ|" });
  statusLine(el, model);
  const ch = channel(model);
  let local = model.get("points").map(p => p.slice());
  const refit = () => { const sc = model.get("scene"); P.fit([...local, ...XY(sc.control), ...XY(sc.offset)], 0.12); };
  const draw = () => {
    const sc = model.get("scene");
    P.line("comb", XY(sc.comb), "ss-comb");
    P.line("combtip", XY(sc.comb_tip), "ss-combtip");
    P.line("poly", XY(sc.control), "ss-poly");
    P.line("tri", local, "ss-tri");
    P.line("offset", XY(sc.offset), "ss-offset");
    P.bezier("curve", XY(sc.control), "ss-curve");
    P.handles("h", local, "ss-handle", onDrag, 7, ["P0", "V", "P3"]);
    ["P0", "V", "P3"].forEach((n, i) => P.label("lab" + i, local[i], n));
    L.fit([...XY(sc.lcg), ...XY(sc.lcg_fit)]);
    L.line("lcg", XY(sc.lcg), "ss-curve");
    L.line("fit", XY(sc.lcg_fit), "ss-fit");
    L.title.textContent = sc.slope_text || "LCG";
    L.title.setAttribute("data-slope", sc.slope === null || sc.slope === undefined ? "" : String(sc.slope));
    stats().frames.push(performance.now());
  };
  function onDrag(i, xy, phase) {
    local[i] = xy;
    P.handles("h", local, "ss-handle", onDrag, 7);
    P.line("tri", local, "ss-tri");
    const pts = local.map(p => p.slice());
    ch.send({ points: pts });
    if (phase === "end") dragEnded = true;
  }
  let dragEnded = false;
  model.on("change:scene", () => { stats().lastAnswer = performance.now(); draw(); });
  model.on("change:points", () => { if (!ch.busy) { local = model.get("points").map(p => p.slice()); draw(); } });
  model.on("change:revision", () => {
    if (!ch.busy) {
      local = model.get("points").map(p => p.slice());
      if (dragEnded) { dragEnded = false; refit(); }
      draw();
    }
  });
  refit();
  draw();
}

// ------------------------------------------------------------------------------- spline
function spline(el, model) {
  const row = document.createElement("div"); row.className = "ss-row"; el.appendChild(row);
  const C = new Panel(row, { width: 460, height: 400, title: "spline: drag the points" });
  const E = new Panel(row, { width: 360, height: 400, title: "evolute: drag a knot" });
  const R = new Panel(el, { width: 824, height: 230, title: "radius of curvature: drag a knot up/down, a span end sideways", equal: false, xlabel: "s", ylabel: "ρ" });
  statusLine(el, model);
  const ch = channel(model);
  let local = model.get("points").map(p => p.slice());
  let dragEnded = false;
  const refit = () => {
    const sc = model.get("scene");
    C.fit([...local, ...XY(sc.curve)], 0.06);
    E.fit([...XY(sc.evolute_knots), ...XY(sc.evolute_view), ...XY(sc.curve)], 0.06);
    R.fit([...XY(sc.knots), ...XY(sc.radius)], 0.08);
  };
  const draw = () => {
    const sc = model.get("scene");
    C.line("curve", XY(sc.curve), "ss-curve");
    C.line("evol", XY(sc.evolute), "ss-evolute");
    C.handles("pts", local, "ss-handle", onPoint, 6);
    E.line("curve", XY(sc.curve), "ss-ghost");
    E.line("evol", XY(sc.evolute), "ss-evolute-bold");
    E.handles("ek", XY(sc.evolute_knots), "ss-handle ss-small", sc.evolute_editable ? onEvolute : null, 5);
    R.line("rho", XY(sc.radius), "ss-curve");
    R.line("zero", [[sc.length_range ? sc.length_range[0] : 0, 0], [sc.length_range ? sc.length_range[1] : 1, 0]], "ss-axisline");
    R.handles("knots", XY(sc.knots), "ss-handle ss-small", onKnot, 5);
    R.handles("bounds", XY(sc.bounds), "ss-bound", onBound, 5);
    const slopes = sc.span_slopes || [];
    XY(sc.span_mid).forEach((p, i) => R.label("sl" + i, p, slopes[i], "ss-slope"));
    for (let i = XY(sc.span_mid).length; R.paths["sl" + i]; i++) R.label("sl" + i, null, "");
    stats().frames.push(performance.now());
  };
  let dragKnot = null;
  function onPoint(i, xy, phase) {
    local[i] = xy;
    C.handles("pts", local, "ss-handle", onPoint, 6);
    const pts = local.map(p => p.slice());
    ch.send({ points: pts });
    if (phase === "end") dragEnded = true;
  }
  let seq = 0;
  function action(a, phase) {
    a.seq = ++seq;
    ch.send({ action: a });
    if (phase === "end") dragEnded = true;
  }
  function onKnot(i, xy, phase) { action({ op: "radius", index: i, value: xy[1] }, phase); }
  function onBound(i, xy, phase) { action({ op: "boundary", index: i + 1, value: xy[0] }, phase); }
  function onEvolute(i, xy, phase) { action({ op: "evolute", index: i, value: xy }, phase); }
  model.on("change:scene", () => { stats().lastAnswer = performance.now(); draw(); });
  model.on("change:revision", () => {
    if (!ch.busy) {
      local = model.get("points").map(p => p.slice());
      if (dragEnded) { dragEnded = false; refit(); }
      draw();
    }
  });
  refit();
  draw();
}

// ------------------------------------------------------------------------------- PH quintic
function phQuintic(el, model) {
  const row = document.createElement("div"); row.className = "ss-row"; el.appendChild(row);
  const P = new Panel(row, { width: 520, height: 420, title: "PH quintic Hermite interpolants: drag the ends and handles" });
  const L = new Panel(row, { width: 360, height: 420, title: "LCG of the best", equal: false, xlabel: "log|ρ|", ylabel: "log|ρ ds/dρ|" });
  statusLine(el, model);
  const ch = channel(model);
  let local = model.get("handles").map(p => p.slice());
  let dragEnded = false;
  const refit = () => { const sc = model.get("scene"); P.fit([...local, ...[].concat(...(sc.curves || []).map(XY))], 0.06); };
  const draw = () => {
    const sc = model.get("scene");
    (sc.curves || []).forEach((c, k) => P.line("c" + k, XY(c), k === sc.best ? "ss-curve" : "ss-ghost"));
    P.line("comb", XY(sc.comb), "ss-comb");
    P.line("arms", [local[0], local[1], null, local[2], local[3]], "ss-tri");
    P.handles("h", local, "ss-handle", onDrag, 7);
    ["P0", "H0", "H1", "P1"].forEach((n, i) => P.label("lab" + i, local[i], n));
    L.fit(XY(sc.lcg));
    L.line("lcg", XY(sc.lcg), "ss-curve");
    L.title.textContent = sc.slope_text || "LCG";
    stats().frames.push(performance.now());
  };
  function onDrag(i, xy, phase) {
    if (i === 0 || i === 3) { const j = i === 0 ? 1 : 2; local[j] = [local[j][0] + xy[0] - local[i][0], local[j][1] + xy[1] - local[i][1]]; }
    local[i] = xy;
    P.handles("h", local, "ss-handle", onDrag, 7);
    const h = local.map(p => p.slice());
    if (phase === "end") {
      dragEnded = true;
      ch.send({ handles: h, released: (model.get("released") || 0) + 1 });
    } else {
      ch.send({ handles: h });
    }
  }
  model.on("change:scene", () => { stats().lastAnswer = performance.now(); draw(); });
  model.on("change:revision", () => {
    if (!ch.busy) {
      local = model.get("handles").map(p => p.slice());
      if (dragEnded) { dragEnded = false; refit(); }
      draw();
    }
  });
  refit();
  draw();
}

const EDITORS = { ph_cubic: phCubic, spline: spline, ph_quintic: phQuintic };

function render({ model, el }) {
  el.classList.add("ss-editor");
  const kind = model.get("_editor");
  el.setAttribute("data-editor", kind);
  EDITORS[kind](el, model);
}

export default { render };
