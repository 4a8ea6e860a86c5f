// The console: the form, the live plan, simulations, analyses and exports,
// each a request to the documented /v1 API.

import { Problem, curl, post, postJson, setApiKey } from "./api.js";
import { MapView, ramp } from "./map.js";
import { lineChart, redraw } from "./charts.js";
import { Playback } from "./playback.js";
import { FLEET_SIMULATION_FORMATS, PLAN_FORMATS, SIMULATION_FORMATS, download, offerFormats } from "./exports.js";

const $ = (id) => document.getElementById(id);
const PAPER_POLYGON = [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]];
const PLAN_DEBOUNCE_MS = 250;

const state = {
  type: "polygon", // the contour type the undo stack last saw
  vertices: PAPER_POLYGON.map((p) => [...p]),
  circle: { x: 0, y: 0, r: 5 },
  undo: [],
  plan: null,
  planSeq: 0,
  planAbort: null,
  fitPending: true,
};

// Figures the page keeps about itself, for its tests and benchmark (the
// last plan's request with any chaos secret left out).
const stats = { plansDrawn: 0, planDrawnAt: 0, planWaypoints: 0, planBody: null };

const map = new MapView($("map"), $("map-base"), $("map-overlay"));
const playback = new Playback(map, {
  play: $("play"), speed: $("speed"), time: $("time"), timeLabel: $("time-label"), pose: $("robot-pose"),
});
window.patrolConsole = { map, playback, stats };

// --- reading the form ------------------------------------------------------

class FieldProblem extends Error {
  constructor(field, message) {
    super(message);
    this.field = field;
  }
}

/** The number in input `id`, or undefined when it is empty. */
function number(id) {
  const el = $(id);
  if (el.validity?.badInput) throw new FieldProblem(el, "This is not a number.");
  const text = el.value.trim();
  return text === "" ? undefined : Number(text);
}

/** Drops the members whose value is undefined. */
function compact(object) {
  return Object.fromEntries(Object.entries(object).filter(([, v]) => v !== undefined));
}

function contourType() {
  return $("contour-type").value;
}

function usesVertices() {
  return contourType() === "polygon" || contourType() === "spline";
}

function contour() {
  switch (contourType()) {
    case "polygon":
      return { type: "polygon", vertices: state.vertices };
    case "spline":
      return { type: "spline", points: state.vertices, boundary: $("spline-boundary").value };
    case "circle":
      return { type: "circle", center: [number("circle-x") ?? 0, number("circle-y") ?? 0], radius: number("circle-radius") };
    default: {
      const text = $("geojson").value.trim();
      if (text === "") throw new FieldProblem($("geojson"), "Paste or upload a GeoJSON Polygon, closed LineString or Feature.");
      try {
        return { type: "geojson", geojson: JSON.parse(text) };
      } catch (e) {
        throw new FieldProblem($("geojson"), `This is not JSON: ${e.message}`);
      }
    }
  }
}

function origin() {
  const text = $("origin").value.trim();
  if (text === "") return undefined;
  const parts = text.split(/[\s,]+/).filter(Boolean).map(Number);
  if (parts.length !== 2 || parts.some((v) => !Number.isFinite(v))) {
    throw new FieldProblem($("origin"), "Give the origin as two numbers: longitude, latitude (degrees).");
  }
  return parts;
}

function seed() {
  switch ($("seed-mode").value) {
    case "key":
      return { key: $("seed-key").value };
    case "secret":
      return { secret: $("secret").value.trim() };
    default:
      return { x: number("seed-x"), y: number("seed-y") };
  }
}

function chaos() {
  const keyed = $("seed-mode").value === "secret";
  return compact({ seed: seed(), reseed_every: keyed ? number("reseed-every") : undefined });
}

function vicinity() {
  const adaptation = $("adaptation").value;
  if (adaptation === "none") return undefined;
  return { diameter: number("diameter"), adaptation, orientation: $("orientation").value };
}

function sampling() {
  return $("sampling-mode").value === "samples" ? { samples: number("samples") } : { spacing: number("spacing") };
}

/** What every request about this patrol shares. */
function patrolBody() {
  return compact({ contour: contour(), ...sampling(), vicinity: vicinity(), chaos: chaos(), origin: origin() });
}

function planBody() {
  const length = $("length-mode").value === "count" ? { count: number("count") } : { laps: number("laps") };
  return { ...patrolBody(), ...length };
}

function robotsCount() {
  return number("robots") ?? 1;
}

function robot(withOutput) {
  return compact({
    k1: number("k1"), k2: number("k2"), v_max: number("v-max"),
    output_interval: withOutput ? number("output-interval") : undefined,
  });
}

function end() {
  return $("end-mode").value === "laps" ? { laps: number("end-laps") } : { duration: number("end-duration") };
}

function fleetRobots() {
  const k = robotsCount();
  if (!Number.isInteger(k) || k < 1) return k; // the service names the problem
  return Array.from({ length: k }, (_, i) => ({ id: `robot-${i + 1}` }));
}

function simulationRequest() {
  const body = { ...patrolBody(), robot: robot(true), end: end() };
  const range = number("sensor-range");
  if (range !== undefined) body.surveillance = { sensor_range: range };
  if (robotsCount() === 1) return { path: "/v1/simulations", body };
  return { path: "/v1/fleet/simulations", body: { ...body, robots: fleetRobots() } };
}

/** `body` with its chaos secret, if any, replaced by a mark. */
function withoutSecret(body) {
  if (typeof body.chaos?.seed?.secret !== "string") return body;
  return { ...body, chaos: { ...body.chaos, seed: { secret: "(hidden)" } } };
}

function onEarth() {
  return contourType() === "geojson" || $("origin").value.trim() !== "";
}

// --- showing problems at their fields --------------------------------------

function visible(el) {
  return !el.closest("[hidden]");
}

/** The visible input whose pointer is the longest prefix of `pointer`. */
function fieldFor(pointer) {
  let best = null, bestLength = -1;
  for (const el of document.querySelectorAll("[data-pointer]")) {
    if (!visible(el)) continue;
    for (const p of el.dataset.pointer.split(" ")) {
      const matches = pointer === p || pointer.startsWith(`${p}/`);
      if (matches && p.length > bestLength) { best = el; bestLength = p.length; }
    }
  }
  return best;
}

function markField(el, message) {
  el.setAttribute("aria-invalid", "true");
  const note = el.closest(".field")?.querySelector(".field-error");
  if (!note) return false;
  note.id = `${el.id}-error`;
  note.textContent = note.hidden ? message : `${note.textContent} ${message}`;
  note.hidden = false;
  el.setAttribute("aria-describedby", note.id);
  return true;
}

function clearProblems() {
  for (const el of document.querySelectorAll("[aria-invalid]")) {
    el.removeAttribute("aria-invalid");
    el.removeAttribute("aria-describedby");
  }
  for (const note of document.querySelectorAll(".field-error")) {
    note.hidden = true;
    note.textContent = "";
  }
  $("problem").hidden = true;
}

function banner(text) {
  $("problem").textContent = text;
  $("problem").hidden = false;
}

/** Shows an error: each invalid member at its field, the rest above. */
function showProblem(error) {
  if (error.name === "AbortError") return;
  if (error instanceof FieldProblem) {
    markField(error.field, error.message);
    setStatus(error.message);
    return;
  }
  if (!(error instanceof Problem)) {
    banner(String(error));
    setStatus("Something went wrong");
    return;
  }
  const elsewhere = [];
  for (const { pointer, detail } of error.errors) {
    const field = pointer ? fieldFor(pointer) : null;
    if (!field || !markField(field, detail)) elsewhere.push(pointer ? `${pointer}: ${detail}` : detail);
  }
  if (elsewhere.length > 0) banner(elsewhere.join("\n"));
  setStatus(error.body.title || error.message);
}

/** What `make` builds from the form, or undefined once its problem is shown. */
function built(make) {
  try {
    return make();
  } catch (e) {
    showProblem(e);
    return undefined;
  }
}

function setStatus(text, busy = false) {
  $("status").textContent = text;
  $("status").classList.toggle("busy", busy);
}

// --- the plan ----------------------------------------------------------------

let planTimer = 0;

function schedulePlan() {
  clearTimeout(planTimer);
  planTimer = setTimeout(updatePlan, PLAN_DEBOUNCE_MS);
}

async function updatePlan() {
  clearProblems();
  state.planAbort?.abort();
  if (usesVertices() && state.vertices.length < 2) {
    state.plan = null;
    map.setPlan(null);
    $("plan-summary").textContent = "Click on the map to place the boundary's vertices (two at least).";
    setStatus("Draw a boundary");
    return;
  }
  const body = built(planBody);
  if (!body) return;
  const abort = new AbortController();
  state.planAbort = abort;
  const seq = ++state.planSeq;
  setStatus("Planning…", true);
  const started = performance.now();
  try {
    const plan = await postJson("/v1/plans", body, { signal: abort.signal });
    if (seq !== state.planSeq) return;
    state.plan = plan;
    stats.planBody = withoutSecret(body);
    drawPlan(plan, body);
    const ms = performance.now() - started;
    setStatus(`Planned ${plan.waypoints.length} waypoints in ${ms.toFixed(0)} ms`);
  } catch (e) {
    if (seq === state.planSeq) showProblem(e);
  }
}

/** Forgets the simulation and the watch, made for another patrol. */
function forgetResults() {
  playback.clear();
  $("laps-table").replaceChildren();
  $("watch-chart").hidden = true;
  $("watch-summary").textContent = "";
  map.setStrip(null);
}

function drawPlan(plan, body) {
  const { count, laps, ...patrol } = body;
  const key = JSON.stringify(patrol);
  if (state.patrolKey !== undefined && key !== state.patrolKey) forgetResults();
  state.patrolKey = key;
  const n = plan.waypoints.length;
  const xs = new Float64Array(n), ys = new Float64Array(n);
  plan.waypoints.forEach((w, i) => { xs[i] = w.x; ys[i] = w.y; });
  map.setPlan({ contour: plan.contour.points, xs, ys, diameter: body.vicinity?.diameter ?? 0 });
  if (state.fitPending) {
    state.fitPending = false;
    map.fit();
  }
  requestAnimationFrame(() => {
    stats.plansDrawn += 1;
    stats.planDrawnAt = performance.now();
    stats.planWaypoints = n;
  });
  const c = plan.containment;
  const parts = [
    `${n} waypoints`,
    `perimeter ${plan.contour.perimeter.toFixed(2)} m, ${plan.contour.samples} samples`,
  ];
  if (c) parts.push(`farthest from the contour ${c.max_distance_to_curve.toFixed(3)} m (mean ${c.mean_distance_to_curve.toFixed(3)} m)`);
  if (plan.projection) {
    const [lon, lat] = plan.projection.origin;
    parts.push(`origin ${lon.toFixed(6)}, ${lat.toFixed(6)}; lengths within ${plan.projection.max_length_error.toExponential(1)} m of the ground`);
  }
  $("plan-summary").textContent = parts.join(" · ");
  $("plan-summary").dataset.waypoints = String(n);
  $("plan-summary").dataset.maxDistance = c ? String(c.max_distance_to_curve) : "";
  refreshFormats();
}

// --- editing the boundary --------------------------------------------------

function snapshot() {
  return { type: state.type, vertices: state.vertices.map((v) => [...v]), circle: { ...state.circle } };
}

function pushUndo() {
  const now = snapshot();
  const last = state.undo.at(-1);
  if (last && JSON.stringify(last) === JSON.stringify(now)) return;
  state.undo.push(now);
  if (state.undo.length > 200) state.undo.shift();
}

function undo() {
  // Steps saved when an input took the focus may equal what is on screen.
  const now = JSON.stringify(snapshot());
  let last;
  do last = state.undo.pop(); while (last && JSON.stringify(last) === now);
  if (!last) return;
  $("contour-type").value = last.type;
  state.type = last.type;
  state.vertices = last.vertices;
  state.circle = last.circle;
  syncContourInputs();
  showContourFields();
  schedulePlan();
}

function verticesText() {
  return state.vertices.map(([x, y]) => `${+x.toFixed(4)}, ${+y.toFixed(4)}`).join("\n");
}

/** The map and the text fields from the state. */
function syncContourInputs() {
  if (document.activeElement !== $("vertices")) $("vertices").value = verticesText();
  $("circle-x").value = String(+state.circle.x.toFixed(4));
  $("circle-y").value = String(+state.circle.y.toFixed(4));
  $("circle-radius").value = String(+state.circle.r.toFixed(4));
  map.setEdit({
    kind: usesVertices() ? "vertices" : contourType() === "circle" ? "circle" : "none",
    vertices: state.vertices,
    circle: state.circle,
  });
}

function parseVertices() {
  const lines = $("vertices").value.split("\n").map((l) => l.trim()).filter(Boolean);
  const vertices = [];
  for (const [i, line] of lines.entries()) {
    const parts = line.split(/[\s,;]+/).filter(Boolean).map(Number);
    if (parts.length !== 2 || parts.some((v) => !Number.isFinite(v))) {
      throw new FieldProblem($("vertices"), `Line ${i + 1} ("${line}"): give two numbers, x, y in metres.`);
    }
    vertices.push(parts);
  }
  return vertices;
}

function showContourFields() {
  const type = contourType();
  for (const el of document.querySelectorAll("[data-for]")) el.hidden = !el.dataset.for.split(" ").includes(type);
}

function showChoices() {
  const show = (attr, value) => {
    for (const el of document.querySelectorAll(`[data-${attr}]`)) el.hidden = el.dataset[attr] !== value;
  };
  show("sampling", $("sampling-mode").value);
  show("length", $("length-mode").value);
  show("seed", $("seed-mode").value);
  show("end", $("end-mode").value);
}

map.on("editstart", pushUndo);
map.on("editend", () => schedulePlan());
map.on("vertices", (vertices) => {
  state.vertices = vertices;
  syncContourInputs();
  schedulePlan();
});
map.on("circle", (circle) => {
  state.circle = circle;
  syncContourInputs();
  schedulePlan();
});

$("vertices").addEventListener("focus", pushUndo);
$("vertices").addEventListener("input", () => {
  try {
    state.vertices = parseVertices();
    clearProblems();
    map.setEdit({ vertices: state.vertices });
    schedulePlan();
  } catch (e) {
    // The last valid vertices are not planned over the typo.
    clearTimeout(planTimer);
    clearProblems();
    showProblem(e);
  }
});
for (const id of ["circle-x", "circle-y", "circle-radius"]) {
  $(id).addEventListener("focus", pushUndo);
  $(id).addEventListener("input", () => {
    const r = number("circle-radius");
    state.circle = { x: number("circle-x") ?? 0, y: number("circle-y") ?? 0, r: Number.isFinite(r) && r > 0 ? r : state.circle.r };
    map.setEdit({ circle: state.circle });
    schedulePlan();
  });
}
$("contour-type").addEventListener("change", () => {
  pushUndo();
  state.type = contourType();
  showContourFields();
  syncContourInputs();
  state.fitPending = true;
  schedulePlan();
});
$("undo").addEventListener("click", undo);
$("clear").addEventListener("click", () => {
  pushUndo();
  state.vertices = [];
  syncContourInputs();
  schedulePlan();
});
$("fit").addEventListener("click", () => map.fit());
$("geojson-file").addEventListener("change", async () => {
  const file = $("geojson-file").files[0];
  if (!file) return;
  $("geojson").value = await file.text();
  state.fitPending = true;
  schedulePlan();
});
$("geojson").addEventListener("input", () => {
  state.fitPending = true;
  schedulePlan();
});
document.addEventListener("keydown", (ev) => {
  const typing = ev.target.matches?.("input, textarea, select");
  if ((ev.ctrlKey || ev.metaKey) && ev.key === "z" && !typing) {
    ev.preventDefault();
    undo();
  }
});

// Every other input of the plan form re-plans.
for (const el of $("plan-form").querySelectorAll("input, select")) {
  if (["vertices", "geojson", "geojson-file", "circle-x", "circle-y", "circle-radius", "contour-type"].includes(el.id)) continue;
  el.addEventListener("input", () => {
    showChoices();
    schedulePlan();
  });
}
$("new-secret").addEventListener("click", () => {
  const bytes = crypto.getRandomValues(new Uint8Array(32));
  $("secret").value = Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join("");
  schedulePlan();
});
$("key-form").addEventListener("submit", (ev) => {
  ev.preventDefault();
  $("api-key").blur();
});
$("api-key").addEventListener("change", () => {
  setApiKey($("api-key").value);
  schedulePlan();
});

// --- runs ----------------------------------------------------------------------

const runs = {};

/**
 * A new run of `kind` (simulation, watch, analysis), cancelling the one
 * under way: its abort signal, and whether it is still the latest.
 */
function begin(kind) {
  runs[kind]?.abort();
  const controller = new AbortController();
  runs[kind] = controller;
  return { signal: controller.signal, current: () => runs[kind] === controller };
}

// --- simulation ----------------------------------------------------------------

function lapTable(runs) {
  const table = document.createElement("table");
  const head = ["robot", "lap", "time (s)", "length (m)", "mean speed (m/s)", "max from contour (m)", "coverage"];
  table.createTHead().insertRow().append(...head.map((h) => Object.assign(document.createElement("th"), { textContent: h })));
  const body = table.createTBody();
  for (const run of runs) {
    for (const lap of run.laps) {
      const row = body.insertRow();
      const cells = [run.id, lap.lap, lap.time.toFixed(2), lap.length.toFixed(2), lap.mean_speed.toFixed(3),
        lap.max_distance_from_contour.toFixed(3), lap.coverage === undefined || lap.coverage === null ? "" : lap.coverage.toFixed(3)];
      for (const c of cells) row.insertCell().textContent = String(c);
    }
  }
  if (body.rows.length === 0) {
    body.insertRow().insertCell().textContent = "No lap was completed.";
  }
  $("laps-table").replaceChildren(table);
}

async function runSimulation() {
  clearProblems();
  const request = built(simulationRequest);
  if (!request) return;
  setStatus("Simulating…", true);
  const run = begin("simulation");
  try {
    const response = await postJson(request.path, request.body, { signal: run.signal });
    if (!run.current()) return;
    const runs = response.robots
      ? response.robots.map((r) => ({ id: r.id, samples: r.samples, laps: r.laps }))
      : [{ id: "robot", samples: response.samples, laps: response.laps }];
    playback.load(runs);
    lapTable(runs);
    const seconds = Math.max(...runs.map((r) => r.samples.at(-1)?.t ?? 0));
    setStatus(`Simulated ${runs.length} robot${runs.length > 1 ? "s" : ""} for ${seconds.toFixed(1)} s`);
    refreshFormats();
  } catch (e) {
    if (run.current()) showProblem(e);
  }
}

async function runWatch() {
  clearProblems();
  setStatus("Watching the boundary…", true);
  const run = begin("watch");
  const { signal } = run;
  try {
    const base = { ...patrolBody(), robot: robot(false), end: end(), surveillance: { sensor_range: number("sensor-range") } };
    if (robotsCount() === 1) {
      // The surveillance analysis takes no origin: its local frame is the
      // contour's own, which an origin may move the plan's away from.
      const { origin, ...unplaced } = base;
      const out = await postJson("/v1/analysis/surveillance", { ...unplaced, profile: true }, { signal });
      if (!run.current()) return;
      const profile = out.profile;
      const first = state.plan?.contour.points[0];
      const shift = origin && first && profile.length > 0 ? [first[0] - profile[0].x, first[1] - profile[0].y] : [0, 0];
      const worst = Math.max(...profile.map((p) => p.worst_idleness), 1e-9);
      map.setStrip({
        points: profile.map((p) => [p.x + shift[0], p.y + shift[1]]),
        values: profile.map((p) => p.worst_idleness / worst),
      });
      lineChart($("watch-chart"), {
        title: "Idleness along the boundary",
        xLabel: "arc length (m)", yLabel: "seconds",
        series: [
          { name: "worst idleness", points: profile.map((p) => [p.arc_position, p.worst_idleness]) },
          { name: "mean idleness", points: profile.map((p) => [p.arc_position, p.mean_idleness]), dashed: true },
        ],
      });
      const s = out.surveillance;
      $("watch-summary").textContent = `Worst idleness ${s.worst_idleness.toFixed(1)} s, mean ${s.mean_idleness.toFixed(1)} s, `
        + `${(s.watched_fraction * 100).toFixed(1)} % of ${s.boundary_points} boundary points seen. `
        + "The strip on the map: worst idleness, dark = watched often, yellow = the longest gap.";
    } else {
      const body = { ...base, robots: fleetRobots(), tau: number("tau"), trials: number("trials") };
      const out = await postJson("/v1/fleet/analysis/detection", body, { signal });
      if (!run.current()) return;
      const profile = out.chaotic.profile;
      map.setStrip({ points: profile.map((p) => [p.x, p.y]), values: profile.map((p) => 1 - p.probability) });
      lineChart($("watch-chart"), {
        title: `Detection probability against an intruder who needs τ = ${out.tau} s`,
        xLabel: "arc length (m)", yLabel: "probability",
        series: [
          { name: "chaotic fleet", points: profile.map((p) => [p.arc_position, p.probability]) },
          { name: "95 % interval", points: profile.map((p) => [p.arc_position, p.interval[0]]), dashed: true, colour: "#9aa5b5" },
          { name: "", points: profile.map((p) => [p.arc_position, p.interval[1]]), dashed: true, colour: "#9aa5b5" },
        ],
      });
      const w = out.chaotic.weakest;
      $("watch-summary").textContent = `Weakest point at ${w.arc_position.toFixed(2)} m: detected with probability ${w.probability.toFixed(3)} `
        + `(${w.interval[0].toFixed(3)}–${w.interval[1].toFixed(3)}); mean ${out.chaotic.mean_probability.toFixed(3)} over ${out.chaotic.trials} trials. `
        + `A deterministic sweep's worst idleness: ${out.sweep.worst_idleness.toFixed(1)} s; ideal ${out.ideal_worst_idleness.toFixed(1)} s. `
        + "The strip on the map: dark = always detected, yellow = seldom.";
    }
    setStatus("Measured the watch of the boundary");
  } catch (e) {
    if (run.current()) showProblem(e);
  }
}

$("run-simulation").addEventListener("click", runSimulation);
$("run-watch").addEventListener("click", runWatch);
for (const el of $("simulation-form").querySelectorAll("select")) el.addEventListener("input", showChoices);

// --- analyses ----------------------------------------------------------------

async function runAnalysis(kind) {
  clearProblems();
  setStatus("Analysing…", true);
  const chart = $("analysis-chart");
  const run = begin("analysis");
  const { signal } = run;
  try {
    const patrol = patrolBody();
    delete patrol.origin;
    if (kind === "lyapunov") {
      const body = { ...patrol, iterations: number("iterations"), checkpoints: 60 };
      if ($("seed-mode").value === "secret") delete body.chaos;
      const out = await postJson("/v1/analysis/lyapunov", body, { signal });
      if (!run.current()) return;
      lineChart(chart, {
        title: "Lyapunov exponents as the iterations grow",
        xLabel: "iterations n", yLabel: "exponent", logX: true,
        series: [
          { name: "λ1", points: out.convergence.map((c) => [c.n, c.lambda1]) },
          { name: "λ2", points: out.convergence.map((c) => [c.n, c.lambda2]) },
        ],
        marks: [{ y: out.exponents[0], label: `converged λ1 = ${out.exponents[0].toFixed(4)}` }],
      });
      const fixed = out.fixed_frame ? `; on the waypoints in the fixed frame ${out.fixed_frame.exponent.toFixed(4)}` : "";
      $("analysis-summary").textContent = `λ1 = ${out.exponents[0].toFixed(4)}, λ2 = ${out.exponents[1].toFixed(4)}, `
        + `sum ${out.sum.toFixed(4)} (ln|b| = ${out.ln_abs_b.toFixed(4)})${fixed}.`;
    } else if (kind === "vicinity") {
      const v = patrol.vicinity ?? {};
      const body = compact({
        ...patrol, vicinity: compact({ adaptation: v.adaptation, orientation: v.orientation }), robot: robot(false),
        diameter_min: number("d-min"), diameter_max: number("d-max"), steps: 9, laps: 2,
        mean_speed: number("mean-speed"), target_lap_time: number("target-lap-time"),
      });
      const out = await postJson("/v1/analysis/vicinity", body, { signal });
      if (!run.current()) return;
      const marks = [];
      if (out.recommendation) {
        marks.push({ x: out.recommendation.diameter, label: `d = ${out.recommendation.diameter.toFixed(3)} m` });
        marks.push({ y: out.recommendation.target_lap_time, label: "target" });
      }
      lineChart(chart, {
        title: "Lap time at the mean speed against the vicinity diameter",
        xLabel: "diameter d (m)", yLabel: "lap time (s)",
        series: [
          { name: "lap length / mean speed", points: out.points.map((p) => [p.diameter, p.lap_time]) },
          { name: "simulated lap time", points: out.points.map((p) => [p.diameter, p.simulated_lap_time]), dashed: true },
        ].filter((s) => s.points.some(([, y]) => Number.isFinite(y))),
        marks,
      });
      const r = out.recommendation;
      $("analysis-summary").textContent = r
        ? `Recommended d = ${r.diameter.toFixed(3)} m: a lap of ${r.lap_length.toFixed(2)} m, ${r.lap_time.toFixed(1)} s at ${out.mean_speed} m/s.`
        : `Lap lengths from ${out.points[0].lap_length.toFixed(2)} m to ${out.points.at(-1).lap_length.toFixed(2)} m.`;
    } else {
      const out = await postJson("/v1/analysis/predictability", { ...patrol, observer: { trials: 4 } }, { signal });
      if (!run.current()) return;
      const byNoise = new Map();
      for (const c of out.cells) {
        if (!byNoise.has(c.noise)) byNoise.set(c.noise, []);
        byNoise.get(c.noise).push([c.observations, c.horizon_waypoints.mean]);
      }
      lineChart(chart, {
        title: `Forecast horizon of an observer (${out.mode} mode)`,
        xLabel: "waypoints observed N", yLabel: "horizon (waypoints)", logX: true,
        series: [...byNoise].map(([noise, points]) => ({ name: `σ = ${noise * 1000} mm`, points })),
      });
      $("analysis-summary").textContent = out.mode === "paper"
        ? "The paper's mode: an observer who locks onto the orbit forecasts every later waypoint. Keyed mode bounds the horizon by the re-seeding period."
        : "Keyed mode: no observer forecasts past the end of the current epoch.";
    }
    setStatus("Analysed");
  } catch (e) {
    if (run.current()) showProblem(e);
  }
}

$("run-lyapunov").addEventListener("click", () => runAnalysis("lyapunov"));
$("run-vicinity").addEventListener("click", () => runAnalysis("vicinity"));
$("run-predictability").addEventListener("click", () => runAnalysis("predictability"));

// --- export ----------------------------------------------------------------------

function exportRequest() {
  if ($("export-of").value === "simulation") {
    return { ...simulationRequest(), formats: robotsCount() === 1 ? SIMULATION_FORMATS : FLEET_SIMULATION_FORMATS, stem: "patrol-simulation" };
  }
  return { path: "/v1/plans", body: planBody(), formats: PLAN_FORMATS, stem: "patrol-plan" };
}

function refreshFormats() {
  const formats = $("export-of").value === "simulation"
    ? (robotsCount() === 1 ? SIMULATION_FORMATS : FLEET_SIMULATION_FORMATS)
    : PLAN_FORMATS;
  offerFormats($("export-format"), formats, onEarth());
}

$("export-of").addEventListener("input", refreshFormats);
$("origin").addEventListener("input", refreshFormats);
$("download").addEventListener("click", async () => {
  clearProblems();
  try {
    const { path, body, formats, stem } = exportRequest();
    const format = formats.find((f) => f.type === $("export-format").value) ?? formats[0];
    setStatus("Exporting…", true);
    const saved = await download(path, body, format, stem);
    $("export-status").textContent = `Saved ${saved.name} (${saved.bytes.toLocaleString("en")} bytes).`;
    setStatus(`Exported ${format.name}`);
  } catch (e) {
    showProblem(e);
  }
});
$("copy-curl").addEventListener("click", async () => {
  clearProblems();
  try {
    const { path, body } = exportRequest();
    const text = curl(path, body, $("export-format").value);
    $("curl").textContent = text;
    try {
      await navigator.clipboard.writeText(text);
      $("export-status").textContent = "Copied the curl command.";
    } catch {
      $("export-status").textContent = "The clipboard is not available: select the command below.";
    }
  } catch (e) {
    showProblem(e);
  }
});

// --- tabs ----------------------------------------------------------------------------

const tabs = [...document.querySelectorAll('[role="tab"]')];
function selectTab(tab) {
  for (const t of tabs) {
    const selected = t === tab;
    t.setAttribute("aria-selected", String(selected));
    t.tabIndex = selected ? 0 : -1;
    $(t.getAttribute("aria-controls")).hidden = !selected;
  }
  tab.focus();
  if (tab.id === "tab-export") refreshFormats();
  for (const canvas of $(tab.getAttribute("aria-controls")).querySelectorAll("canvas")) redraw(canvas);
}
for (const [i, tab] of tabs.entries()) {
  tab.addEventListener("click", () => selectTab(tab));
  tab.addEventListener("keydown", (ev) => {
    const d = { ArrowRight: 1, ArrowLeft: tabs.length - 1 }[ev.key];
    if (d) selectTab(tabs[(i + d) % tabs.length]);
  });
}

// --- start -------------------------------------------------------------------------------

showContourFields();
showChoices();
syncContourInputs();
refreshFormats();
updatePlan();
