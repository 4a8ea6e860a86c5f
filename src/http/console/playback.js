// Plays simulated robots back on the map: play, pause, speed and a time
// slider over the sampled states, each robot's pose interpolated between
// its samples and its trail drawn up to it.

import { PALETTE } from "./charts.js";

function wrapAngle(a) {
  return Math.atan2(Math.sin(a), Math.cos(a));
}

/** The last sample index at or before t (binary search). */
function indexAt(ts, t) {
  let lo = 0, hi = ts.length - 1;
  if (t <= ts[0]) return 0;
  if (t >= ts[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) lo = mid; else hi = mid;
  }
  return lo;
}

export class Playback {
  constructor(map, { play, speed, time, timeLabel, pose }) {
    this.map = map;
    this.controls = { play, speed, time, timeLabel, pose };
    this.runs = [];
    this.t = 0;
    this.end = 0;
    this.playing = false;
    this.last = 0;
    play.addEventListener("click", () => (this.playing ? this.pause() : this.play()));
    time.addEventListener("input", () => this.seek(Number(time.value)));
  }

  /** Loads runs: [{id, samples: [{t, x, y, theta}]}]. */
  load(runs) {
    this.pause();
    this.runs = runs.map((run, i) => {
      const n = run.samples.length;
      const ts = new Float64Array(n), xs = new Float64Array(n), ys = new Float64Array(n), th = new Float64Array(n);
      run.samples.forEach((s, k) => { ts[k] = s.t; xs[k] = s.x; ys[k] = s.y; th[k] = s.theta; });
      return { id: run.id, ts, xs, ys, th, colour: PALETTE[i % PALETTE.length] };
    });
    this.end = Math.max(0, ...this.runs.map((r) => (r.ts.length ? r.ts[r.ts.length - 1] : 0)));
    const { play, time } = this.controls;
    time.max = String(this.end);
    time.disabled = this.runs.length === 0;
    play.disabled = this.runs.length === 0;
    this.seek(0);
  }

  clear() {
    this.load([]);
    this.map.setRobots([]);
    this.controls.pose.textContent = "";
  }

  play() {
    if (this.runs.length === 0) return;
    if (this.t >= this.end) this.seek(0);
    this.playing = true;
    this.controls.play.textContent = "Pause";
    this.controls.play.setAttribute("aria-pressed", "true");
    this.last = performance.now();
    requestAnimationFrame((now) => this.tick(now));
  }

  pause() {
    this.playing = false;
    this.controls.play.textContent = "Play";
    this.controls.play.setAttribute("aria-pressed", "false");
  }

  tick(now) {
    if (!this.playing) return;
    const speed = Number(this.controls.speed.value) || 1;
    const dt = Math.min((now - this.last) / 1000, 0.25);
    this.last = now;
    this.seek(Math.min(this.t + dt * speed, this.end));
    if (this.t >= this.end) {
      this.pause();
      return;
    }
    requestAnimationFrame((n) => this.tick(n));
  }

  seek(t) {
    this.t = t;
    const robots = this.runs.map((r) => {
      if (r.ts.length === 0) return { xs: r.xs, ys: r.ys, count: 0, pose: null, colour: r.colour };
      const i = indexAt(r.ts, t);
      const j = Math.min(i + 1, r.ts.length - 1);
      const span = r.ts[j] - r.ts[i];
      const f = span > 0 ? Math.min(Math.max((t - r.ts[i]) / span, 0), 1) : 0;
      const pose = {
        x: r.xs[i] + f * (r.xs[j] - r.xs[i]),
        y: r.ys[i] + f * (r.ys[j] - r.ys[i]),
        theta: r.th[i] + f * wrapAngle(r.th[j] - r.th[i]),
      };
      return { xs: r.xs, ys: r.ys, count: i + 1, pose, colour: r.colour };
    });
    this.map.setRobots(robots);
    const { time, timeLabel, pose } = this.controls;
    time.value = String(t);
    timeLabel.textContent = `${t.toFixed(1)} s of ${this.end.toFixed(1)} s`;
    const first = robots[0]?.pose;
    pose.textContent = first
      ? `${this.runs[0].id ?? "robot"} at (${first.x.toFixed(3)}, ${first.y.toFixed(3)}) m, heading ${first.theta.toFixed(2)} rad`
      : "";
  }
}
