// Line charts on a canvas: axes with round ticks (linear or logarithmic x),
// one line per series, optional vertical and horizontal marks, a legend.

import { niceStep } from "./map.js";

export const PALETTE = ["#1f6feb", "#d7263d", "#2a9d8f", "#f59e0b", "#7b2cbf", "#6c757d"];

function ticks(min, max, target) {
  const step = niceStep((max - min) / target || 1);
  const out = [];
  for (let v = Math.ceil(min / step) * step; v <= max + step * 1e-9; v += step) out.push(+v.toPrecision(12));
  return out;
}

function label(v) {
  const a = Math.abs(v);
  if (a >= 1e4 && Number.isInteger(v)) return v.toLocaleString("en");
  if (a !== 0 && (a >= 1e7 || a < 1e-3)) return v.toExponential(0);
  return String(+v.toPrecision(4));
}

const drawn = new WeakMap();
const watching = new ResizeObserver((entries) => {
  for (const e of entries) if (drawn.has(e.target)) draw(e.target, drawn.get(e.target));
});

/** Draws again the chart last drawn on `canvas` (after it was shown). */
export function redraw(canvas) {
  if (drawn.has(canvas)) draw(canvas, drawn.get(canvas));
}

/**
 * Draws `series` ([{name, points: [[x, y]], colour?, dashed?}]) on `canvas`
 * with `xLabel`, `yLabel`, `logX`, `marks` ([{x?, y?, label}]) and `title`.
 */
export function lineChart(canvas, chart) {
  canvas.hidden = false;
  if (!drawn.has(canvas)) watching.observe(canvas);
  drawn.set(canvas, chart);
  draw(canvas, chart);
}

function draw(canvas, { series, xLabel, yLabel, logX = false, marks = [], title = "" }) {
  if (canvas.clientWidth === 0) return; // hidden: drawn when shown
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(h * dpr);
  const ctx = canvas.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, w, h);
  const fx = (x) => (logX ? Math.log10(x) : x);
  const all = series.flatMap((s) => s.points).filter(([x, y]) => Number.isFinite(fx(x)) && Number.isFinite(y));
  for (const m of marks) {
    if (m.y !== undefined) all.push([all[0]?.[0] ?? 0, m.y]);
  }
  if (all.length === 0) return;
  let xmin = Math.min(...all.map(([x]) => fx(x))), xmax = Math.max(...all.map(([x]) => fx(x)));
  let ymin = Math.min(...all.map(([, y]) => y)), ymax = Math.max(...all.map(([, y]) => y));
  if (xmax === xmin) { xmin -= 0.5; xmax += 0.5; }
  if (ymax === ymin) { ymin -= Math.abs(ymin) * 0.1 + 0.5; ymax += Math.abs(ymax) * 0.1 + 0.5; }
  const pad = (ymax - ymin) * 0.06;
  ymin -= pad; ymax += pad;
  const left = 56, right = 24, top = title ? 40 : 22, bottom = 54;
  const sx = (x) => left + ((fx(x) - xmin) / (xmax - xmin)) * (w - left - right);
  const sy = (y) => h - bottom - ((y - ymin) / (ymax - ymin)) * (h - top - bottom);

  ctx.font = "11px system-ui, sans-serif";
  ctx.fillStyle = "#5b6575";
  ctx.strokeStyle = "#eef0f3";
  ctx.lineWidth = 1;
  if (title) {
    ctx.font = "600 12px system-ui, sans-serif";
    ctx.fillStyle = "#1d2430";
    ctx.fillText(title, left, 16);
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillStyle = "#5b6575";
  }
  for (const y of ticks(ymin, ymax, 5)) {
    ctx.beginPath(); ctx.moveTo(left, sy(y)); ctx.lineTo(w - right, sy(y)); ctx.stroke();
    ctx.fillText(label(y), 4, sy(y) + 4);
  }
  const xt = logX
    ? Array.from({ length: Math.floor(xmax) - Math.ceil(xmin) + 1 }, (_, i) => 10 ** (Math.ceil(xmin) + i))
    : ticks(xmin, xmax, 6);
  for (const x of xt) {
    ctx.beginPath(); ctx.moveTo(sx(x), top); ctx.lineTo(sx(x), h - bottom); ctx.stroke();
    const text = label(x);
    ctx.fillText(text, sx(x) - ctx.measureText(text).width / 2, h - bottom + 14);
  }
  ctx.fillText(xLabel, w - right - ctx.measureText(xLabel).width, h - bottom + 28);
  // The y axis's name above its ticks, where no tick label is.
  ctx.fillText(yLabel, 4, top - 2 > 12 ? top - 2 : 10);

  for (const m of marks) {
    ctx.strokeStyle = "#5b6575";
    ctx.setLineDash([3, 3]);
    ctx.beginPath();
    if (m.x !== undefined) { ctx.moveTo(sx(m.x), top); ctx.lineTo(sx(m.x), h - bottom); }
    if (m.y !== undefined) { ctx.moveTo(left, sy(m.y)); ctx.lineTo(w - right, sy(m.y)); }
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.fillStyle = "#1d2430";
    if (m.x !== undefined) ctx.fillText(m.label, sx(m.x) + 4, top + 12);
    if (m.y !== undefined) ctx.fillText(m.label, left + 4, sy(m.y) - 4);
  }

  let legendX = left + 8;
  series.forEach((s, i) => {
    const colour = s.colour ?? PALETTE[i % PALETTE.length];
    ctx.strokeStyle = colour;
    ctx.lineWidth = 2;
    ctx.setLineDash(s.dashed ? [6, 4] : []);
    ctx.beginPath();
    let pen = false;
    for (const [x, y] of s.points) {
      if (!Number.isFinite(fx(x)) || !Number.isFinite(y)) { pen = false; continue; }
      if (pen) ctx.lineTo(sx(x), sy(y)); else ctx.moveTo(sx(x), sy(y));
      pen = true;
    }
    ctx.stroke();
    if (s.points.length < 40) {
      ctx.fillStyle = colour;
      for (const [x, y] of s.points) {
        if (!Number.isFinite(fx(x)) || !Number.isFinite(y)) continue;
        ctx.beginPath(); ctx.arc(sx(x), sy(y), 2.5, 0, 2 * Math.PI); ctx.fill();
      }
    }
    // The legend sits below the plot, on its own line, so that it hides
    // no line and no axis name.
    ctx.setLineDash([]);
    if (!s.name) return;
    const lx = legendX, ly = h - 4;
    ctx.beginPath(); ctx.moveTo(lx, ly - 4); ctx.lineTo(lx + 16, ly - 4); ctx.stroke();
    ctx.fillStyle = "#1d2430";
    ctx.fillText(s.name, lx + 20, ly);
    legendX += 28 + ctx.measureText(s.name).width;
  });
}
