// The map: a canvas in metres (x east, y north) with a grid and a scale,
// the sampled contour and its vicinity band, the waypoints coloured by
// index, the start and direction of travel, a colour strip along the
// boundary, and the robots. The base layer (everything but the editing
// handles and the robots) is drawn only when it changes, so playing a
// simulation redraws just the overlay, whatever the number of waypoints.

const HANDLE_PX = 9;
const COLOUR_BUCKETS = 48;

/** A colour for t in [0, 1]: dark blue through teal and green to yellow. */
export function ramp(t) {
  const stops = [
    [68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37],
  ];
  const x = Math.min(Math.max(t, 0), 1) * (stops.length - 1);
  const i = Math.min(Math.floor(x), stops.length - 2);
  const f = x - i;
  const c = stops[i].map((v, k) => Math.round(v + f * (stops[i + 1][k] - v)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

/** A 1, 2 or 5 times a power of ten, at least `x`. */
export function niceStep(x) {
  const p = 10 ** Math.floor(Math.log10(x));
  for (const m of [1, 2, 5, 10]) if (m * p >= x) return m * p;
  return 10 * p;
}

function formatMetres(v) {
  const a = Math.abs(v);
  if (a >= 1000) return `${+(v / 1000).toPrecision(4)} km`;
  if (a > 0 && a < 0.01) return `${+(v * 1000).toPrecision(3)} mm`;
  return `${+v.toPrecision(4)} m`;
}

export class MapView {
  constructor(container, base, overlay) {
    this.container = container;
    this.base = base;
    this.overlay = overlay;
    this.view = { cx: 0, cy: 0, scale: 20 };
    this.plan = null; // {contour: [[x, y]], xs, ys, diameter}
    this.edit = { kind: "vertices", vertices: [], circle: null, selected: -1 };
    this.strip = null; // {points: [[x, y]], values: [t in 0..1]}
    this.robots = []; // [{xs, ys, count (trail so far), pose: {x, y, theta}, colour}]
    this.listeners = {};
    this.dirty = { base: true, overlay: true };
    this.pending = false;
    this.baseDraws = 0;
    this.bindPointer();
    this.bindKeys();
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  on(event, handler) {
    this.listeners[event] = handler;
  }

  emit(event, ...args) {
    this.listeners[event]?.(...args);
  }

  // --- geometry ---------------------------------------------------------

  size() {
    return { w: this.base.clientWidth, h: this.base.clientHeight };
  }

  toScreen(x, y) {
    const { w, h } = this.size();
    const v = this.view;
    return [(x - v.cx) * v.scale + w / 2, h / 2 - (y - v.cy) * v.scale];
  }

  toWorld(px, py) {
    const { w, h } = this.size();
    const v = this.view;
    return [(px - w / 2) / v.scale + v.cx, (h / 2 - py) / v.scale + v.cy];
  }

  /** Frames everything drawn (or a 20 m square about the origin). */
  fit() {
    let xmin = Infinity, ymin = Infinity, xmax = -Infinity, ymax = -Infinity;
    const add = (x, y) => {
      xmin = Math.min(xmin, x); xmax = Math.max(xmax, x);
      ymin = Math.min(ymin, y); ymax = Math.max(ymax, y);
    };
    for (const [x, y] of this.plan?.contour ?? []) add(x, y);
    if (this.edit.kind === "vertices") for (const [x, y] of this.edit.vertices) add(x, y);
    const c = this.edit.circle;
    if (c && this.edit.kind === "circle") { add(c.x - c.r, c.y - c.r); add(c.x + c.r, c.y + c.r); }
    const pad = (this.plan?.diameter ?? 0) / 2;
    if (!Number.isFinite(xmin)) { xmin = -10; xmax = 10; ymin = -10; ymax = 10; }
    xmin -= pad; xmax += pad; ymin -= pad; ymax += pad;
    const { w, h } = this.size();
    const span = Math.max(xmax - xmin, ymax - ymin, 1e-6);
    const sx = (w * 0.88) / Math.max(xmax - xmin, span * 0.05);
    const sy = (h * 0.88) / Math.max(ymax - ymin, span * 0.05);
    this.view = { cx: (xmin + xmax) / 2, cy: (ymin + ymax) / 2, scale: Math.min(sx, sy) };
    this.invalidate(true);
  }

  zoom(factor, px, py) {
    const { w, h } = this.size();
    const [wx, wy] = this.toWorld(px ?? w / 2, py ?? h / 2);
    const scale = Math.min(Math.max(this.view.scale * factor, 1e-4), 1e6);
    this.view.scale = scale;
    const [nx, ny] = this.toWorld(px ?? w / 2, py ?? h / 2);
    this.view.cx += wx - nx;
    this.view.cy += wy - ny;
    this.invalidate(true);
  }

  // --- what is drawn ----------------------------------------------------

  setPlan(plan) {
    this.plan = plan;
    this.base.dataset.waypoints = plan ? String(plan.xs.length) : "0";
    this.invalidate(true);
  }

  setEdit(edit) {
    this.edit = { ...this.edit, ...edit };
    if (this.edit.selected >= this.edit.vertices.length) this.edit.selected = this.edit.vertices.length - 1;
    this.invalidate(false);
  }

  setStrip(strip) {
    this.strip = strip;
    this.invalidate(true);
  }

  setRobots(robots) {
    this.robots = robots;
    this.invalidate(false);
  }

  invalidate(base) {
    if (base) this.dirty.base = true;
    this.dirty.overlay = true;
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.draw();
    });
  }

  resize() {
    const dpr = window.devicePixelRatio || 1;
    for (const canvas of [this.base, this.overlay]) {
      canvas.width = Math.max(1, Math.round(canvas.clientWidth * dpr));
      canvas.height = Math.max(1, Math.round(canvas.clientHeight * dpr));
      canvas.getContext("2d").setTransform(dpr, 0, 0, dpr, 0, 0);
    }
    this.invalidate(true);
  }

  draw() {
    if (this.dirty.base) {
      this.drawBase();
      this.dirty.base = false;
    }
    if (this.dirty.overlay) {
      this.drawOverlay();
      this.dirty.overlay = false;
    }
  }

  drawBase() {
    const ctx = this.base.getContext("2d");
    const { w, h } = this.size();
    ctx.clearRect(0, 0, w, h);
    this.drawGrid(ctx, w, h);
    const plan = this.plan;
    if (plan) {
      this.drawContour(ctx, plan);
      this.drawStrip(ctx);
      this.drawWaypoints(ctx, plan);
      this.drawStart(ctx, plan);
    }
    this.drawScale(ctx, h);
    this.baseDraws += 1;
    this.base.dataset.draws = String(this.baseDraws);
  }

  drawGrid(ctx, w, h) {
    const step = niceStep(70 / this.view.scale);
    const [x0, y1] = this.toWorld(0, 0);
    const [x1, y0] = this.toWorld(w, h);
    ctx.lineWidth = 1;
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillStyle = "#8a94a3";
    for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) {
      const [px] = this.toScreen(x, 0);
      ctx.strokeStyle = Math.abs(x) < step / 2 ? "#b8c0cc" : "#eef0f3";
      ctx.beginPath(); ctx.moveTo(Math.round(px) + 0.5, 0); ctx.lineTo(Math.round(px) + 0.5, h); ctx.stroke();
      ctx.fillText(formatMetres(Math.abs(x) < step / 2 ? 0 : x), px + 3, h - 4);
    }
    for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
      const [, py] = this.toScreen(0, y);
      ctx.strokeStyle = Math.abs(y) < step / 2 ? "#b8c0cc" : "#eef0f3";
      ctx.beginPath(); ctx.moveTo(0, Math.round(py) + 0.5); ctx.lineTo(w, Math.round(py) + 0.5); ctx.stroke();
      ctx.fillText(formatMetres(Math.abs(y) < step / 2 ? 0 : y), 3, py - 3);
    }
  }

  drawScale(ctx, h) {
    const metres = niceStep(100 / this.view.scale);
    const px = metres * this.view.scale;
    ctx.fillStyle = "rgba(255,255,255,0.85)";
    ctx.fillRect(8, h - 44, px + 16, 26);
    ctx.strokeStyle = "#1d2430";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(16, h - 26); ctx.lineTo(16, h - 22); ctx.lineTo(16 + px, h - 22); ctx.lineTo(16 + px, h - 26);
    ctx.stroke();
    ctx.fillStyle = "#1d2430";
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillText(formatMetres(metres), 16, h - 30);
  }

  tracePath(ctx, points, closed) {
    ctx.beginPath();
    points.forEach(([x, y], i) => {
      const [px, py] = this.toScreen(x, y);
      if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
    });
    if (closed) ctx.closePath();
  }

  drawContour(ctx, plan) {
    if (plan.contour.length < 2) return;
    ctx.lineJoin = "round";
    ctx.lineCap = "round";
    if (plan.diameter > 0) {
      this.tracePath(ctx, plan.contour, true);
      ctx.strokeStyle = "rgba(31,111,235,0.13)";
      ctx.lineWidth = Math.max(1, plan.diameter * this.view.scale);
      ctx.stroke();
    }
    this.tracePath(ctx, plan.contour, true);
    ctx.strokeStyle = "#1d2430";
    ctx.lineWidth = 1.5;
    ctx.stroke();
  }

  drawStrip(ctx) {
    const strip = this.strip;
    if (!strip || strip.points.length < 2) return;
    ctx.lineWidth = 7;
    ctx.lineCap = "butt";
    const n = strip.points.length;
    for (let i = 0; i < n; i += 1) {
      const a = strip.points[i];
      const b = strip.points[(i + 1) % n];
      const [ax, ay] = this.toScreen(a[0], a[1]);
      const [bx, by] = this.toScreen(b[0], b[1]);
      ctx.strokeStyle = ramp(strip.values[i]);
      ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(bx, by); ctx.stroke();
    }
  }

  drawWaypoints(ctx, plan) {
    const n = plan.xs.length;
    if (n === 0) return;
    const { w, h } = this.size();
    const v = this.view;
    const ox = w / 2 - v.cx * v.scale;
    const oy = h / 2 + v.cy * v.scale;
    if (n <= 5000) {
      ctx.strokeStyle = "rgba(29,36,48,0.18)";
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (let i = 0; i < n; i += 1) {
        const px = ox + plan.xs[i] * v.scale;
        const py = oy - plan.ys[i] * v.scale;
        if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
      }
      ctx.stroke();
    }
    const size = n <= 2000 ? 4 : n <= 20000 ? 3 : 2;
    const half = size / 2;
    const bucket = Math.ceil(n / COLOUR_BUCKETS);
    for (let b = 0; b * bucket < n; b += 1) {
      ctx.fillStyle = ramp(b / (COLOUR_BUCKETS - 1));
      const end = Math.min(n, (b + 1) * bucket);
      for (let i = b * bucket; i < end; i += 1) {
        ctx.fillRect(ox + plan.xs[i] * v.scale - half, oy - plan.ys[i] * v.scale - half, size, size);
      }
    }
  }

  drawStart(ctx, plan) {
    const [sx, sy] = this.toScreen(plan.xs[0], plan.ys[0]);
    ctx.strokeStyle = "#d7263d";
    ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(sx, sy, 7, 0, 2 * Math.PI); ctx.stroke();
    // The direction of travel: from the first contour sample towards the next.
    const [a, b] = plan.contour;
    if (!b) return;
    const [ax, ay] = this.toScreen(a[0], a[1]);
    const [bx, by] = this.toScreen(b[0], b[1]);
    const angle = Math.atan2(by - ay, bx - ax);
    const len = 26;
    const tx = ax + len * Math.cos(angle), ty = ay + len * Math.sin(angle);
    ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(tx, ty); ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(tx, ty);
    ctx.lineTo(tx - 8 * Math.cos(angle - 0.5), ty - 8 * Math.sin(angle - 0.5));
    ctx.lineTo(tx - 8 * Math.cos(angle + 0.5), ty - 8 * Math.sin(angle + 0.5));
    ctx.closePath();
    ctx.fillStyle = "#d7263d";
    ctx.fill();
  }

  drawOverlay() {
    const ctx = this.overlay.getContext("2d");
    const { w, h } = this.size();
    ctx.clearRect(0, 0, w, h);
    const e = this.edit;
    if (e.kind === "vertices" && e.vertices.length > 0) {
      ctx.setLineDash([4, 4]);
      ctx.strokeStyle = "rgba(29,36,48,0.5)";
      ctx.lineWidth = 1;
      this.tracePath(ctx, e.vertices, e.vertices.length > 2);
      ctx.stroke();
      ctx.setLineDash([]);
      e.vertices.forEach(([x, y], i) => this.drawHandle(ctx, x, y, i === e.selected));
    }
    if (e.kind === "circle" && e.circle) {
      this.drawHandle(ctx, e.circle.x, e.circle.y, e.selected === 0);
      this.drawHandle(ctx, e.circle.x + e.circle.r, e.circle.y, e.selected === 1);
    }
    for (const robot of this.robots) this.drawRobot(ctx, robot);
  }

  drawHandle(ctx, x, y, selected) {
    const [px, py] = this.toScreen(x, y);
    ctx.fillStyle = selected ? "#f59e0b" : "#fff";
    ctx.strokeStyle = "#1d2430";
    ctx.lineWidth = 1.5;
    ctx.fillRect(px - HANDLE_PX / 2, py - HANDLE_PX / 2, HANDLE_PX, HANDLE_PX);
    ctx.strokeRect(px - HANDLE_PX / 2, py - HANDLE_PX / 2, HANDLE_PX, HANDLE_PX);
  }

  drawRobot(ctx, robot) {
    const { xs, ys, count, pose, colour } = robot;
    const v = this.view;
    const { w, h } = this.size();
    const ox = w / 2 - v.cx * v.scale;
    const oy = h / 2 + v.cy * v.scale;
    if (count > 0) {
      ctx.strokeStyle = colour;
      ctx.globalAlpha = 0.75;
      ctx.lineWidth = 2;
      ctx.lineJoin = "round";
      ctx.beginPath();
      ctx.moveTo(ox + xs[0] * v.scale, oy - ys[0] * v.scale);
      for (let i = 1; i < count; i += 1) ctx.lineTo(ox + xs[i] * v.scale, oy - ys[i] * v.scale);
      if (pose) ctx.lineTo(ox + pose.x * v.scale, oy - pose.y * v.scale);
      ctx.stroke();
      ctx.globalAlpha = 1;
    }
    if (!pose) return;
    const px = ox + pose.x * v.scale, py = oy - pose.y * v.scale;
    const a = -pose.theta; // screen y points down
    ctx.fillStyle = colour;
    ctx.strokeStyle = "#fff";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(px + 13 * Math.cos(a), py + 13 * Math.sin(a));
    ctx.lineTo(px + 8 * Math.cos(a + 2.4), py + 8 * Math.sin(a + 2.4));
    ctx.lineTo(px + 8 * Math.cos(a - 2.4), py + 8 * Math.sin(a - 2.4));
    ctx.closePath();
    ctx.stroke();
    ctx.fill();
  }

  // --- editing ----------------------------------------------------------

  handles() {
    const e = this.edit;
    if (e.kind === "vertices") return e.vertices;
    if (e.kind === "circle" && e.circle) return [[e.circle.x, e.circle.y], [e.circle.x + e.circle.r, e.circle.y]];
    return [];
  }

  hit(px, py) {
    const handles = this.handles();
    for (let i = handles.length - 1; i >= 0; i -= 1) {
      const [hx, hy] = this.toScreen(handles[i][0], handles[i][1]);
      if (Math.abs(hx - px) <= HANDLE_PX && Math.abs(hy - py) <= HANDLE_PX) return i;
    }
    return -1;
  }

  /** Moves handle i to world (x, y). */
  moveHandle(i, x, y) {
    const e = this.edit;
    if (e.kind === "vertices") {
      const vertices = e.vertices.map((v, k) => (k === i ? [x, y] : v));
      this.emit("vertices", vertices);
    } else if (e.kind === "circle" && e.circle) {
      const c = e.circle;
      const circle = i === 0 ? { ...c, x, y } : { ...c, r: Math.max(Math.hypot(x - c.x, y - c.y), 1e-3) };
      this.emit("circle", circle);
    }
  }

  select(i) {
    this.edit.selected = i;
    this.invalidate(false);
  }

  bindPointer() {
    const el = this.overlay;
    let gesture = null;
    const position = (ev) => {
      const r = el.getBoundingClientRect();
      return [ev.clientX - r.left, ev.clientY - r.top];
    };
    el.addEventListener("pointerdown", (ev) => {
      if (ev.button !== 0) return;
      el.focus();
      const [px, py] = position(ev);
      const i = this.hit(px, py);
      if (i >= 0) {
        // The undo step is taken on the first move, so that a click that
        // only selects leaves none.
        this.select(i);
        gesture = { kind: "drag", i, moved: false };
      } else {
        gesture = { kind: "pending", px, py, cx: this.view.cx, cy: this.view.cy };
      }
      el.setPointerCapture(ev.pointerId);
    });
    el.addEventListener("pointermove", (ev) => {
      if (!gesture) return;
      const [px, py] = position(ev);
      if (gesture.kind === "drag") {
        if (!gesture.moved) {
          gesture.moved = true;
          this.emit("editstart");
        }
        const [x, y] = this.toWorld(px, py);
        this.moveHandle(gesture.i, x, y);
      } else if (gesture.kind === "pending" && Math.hypot(px - gesture.px, py - gesture.py) > 4) {
        gesture.kind = "pan";
      }
      if (gesture.kind === "pan") {
        this.view.cx = gesture.cx - (px - gesture.px) / this.view.scale;
        this.view.cy = gesture.cy + (py - gesture.py) / this.view.scale;
        this.invalidate(true);
      }
    });
    el.addEventListener("pointerup", (ev) => {
      if (!gesture) return;
      const [px, py] = position(ev);
      if (gesture.kind === "drag") {
        if (gesture.moved) this.emit("editend");
      } else if (gesture.kind === "pending" && this.edit.kind === "vertices") {
        const [x, y] = this.toWorld(px, py);
        this.emit("editstart");
        this.edit.selected = this.edit.vertices.length;
        this.emit("vertices", [...this.edit.vertices, [x, y]]);
        this.emit("editend");
      }
      gesture = null;
    });
    el.addEventListener("dblclick", (ev) => {
      const [px, py] = position(ev);
      const i = this.hit(px, py);
      if (i >= 0 && this.edit.kind === "vertices") this.removeVertex(i);
    });
    el.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const [px, py] = position(ev);
      this.zoom(Math.pow(1.2, -ev.deltaY / 100), px, py);
    }, { passive: false });
  }

  removeVertex(i) {
    this.emit("editstart");
    this.emit("vertices", this.edit.vertices.filter((_, k) => k !== i));
    this.edit.selected = Math.min(i, this.edit.vertices.length - 1);
    this.emit("editend");
  }

  bindKeys() {
    this.overlay.addEventListener("keydown", (ev) => {
      // The browser's own shortcuts (Ctrl+-, Ctrl+0, Alt+arrows) stay its own.
      if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
      const e = this.edit;
      const handles = this.handles();
      const step = niceStep(70 / this.view.scale) / (ev.shiftKey ? 1 : 10);
      const moves = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] };
      if (moves[ev.key] && e.selected >= 0 && e.selected < handles.length) {
        const [dx, dy] = moves[ev.key];
        const [x, y] = handles[e.selected];
        this.emit("editstart");
        this.moveHandle(e.selected, x + dx, y + dy);
        this.emit("editend");
      } else if ((ev.key === "]" || ev.key === "[") && handles.length > 0) {
        const d = ev.key === "]" ? 1 : handles.length - 1;
        this.select(((e.selected < 0 ? (d === 1 ? -1 : 0) : e.selected) + d) % handles.length);
      } else if ((ev.key === "Delete" || ev.key === "Backspace") && e.kind === "vertices" && e.selected >= 0) {
        this.removeVertex(e.selected);
      } else if (ev.key === "Enter" && e.kind === "vertices") {
        this.emit("editstart");
        this.edit.selected = e.vertices.length;
        this.emit("vertices", [...e.vertices, [this.view.cx, this.view.cy]]);
        this.emit("editend");
      } else if (ev.key === "+" || ev.key === "=") {
        this.zoom(1.25);
      } else if (ev.key === "-") {
        this.zoom(0.8);
      } else if (ev.key === "0") {
        this.fit();
      } else {
        return;
      }
      ev.preventDefault();
    });
  }
}
