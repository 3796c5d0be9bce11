// quadgym flight report: the time plots linked to the slider (2-D canvas, no library).
// Schema: quadgym/report/scene.py, docs/report.md.

function eulerDeg(q, i) {
  const [w, x, y, z] = [q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]];
  const d = 180 / Math.PI;
  return [Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)) * d,
          Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x)))) * d,
          Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) * d];
}

const dist = (a, b, i) => Math.hypot(a[3 * i] - b[3 * i], a[3 * i + 1] - b[3 * i + 1], a[3 * i + 2] - b[3 * i + 2]);
const DASHES = [[], [6, 3], [2, 3], [8, 2, 2, 2]];

export function buildPlotData(ep, runs, agents) {
  // Distance to the target (each drone of a fleet to its own), attitude and rotor commands
  // of drone 0, per run in its agent's colour; line styles tell the drones/axes/rotors apart.
  const out = { dt: ep.dt_s, error: [], attitude: [], rotor: [] };
  for (const run of runs) {
    const color = agents[run.agent].color, d0 = run.drones[0], n = run.n;
    run.drones.forEach((d, k) => {
      const target = d.t ?? (k === 0 ? run.target : null);
      if (!target) return;
      out.error.push({ color, values: Array.from({ length: n }, (_, i) => dist(d.p, target, i)),
                       dash: DASHES[k % DASHES.length] });
    });
    const eul = Array.from({ length: n }, (_, i) => eulerDeg(d0.q, i));
    ["roll", "pitch", "yaw"].forEach((_, a) =>
      out.attitude.push({ color, values: eul.map((v) => v[a]), dash: DASHES[a] }));
    if (run.rotor) for (let r = 0; r < 4; r++)
      out.rotor.push({ color, values: Array.from({ length: n }, (_, i) => run.rotor[4 * i + r]), dash: DASHES[r] });
  }
  const top = Math.max(0, ...out.error.flatMap((s) => s.values));
  const [unit, f] = top < 0.01 ? ["mm", 1000] : top < 1 ? ["cm", 100] : ["m", 1];
  out.error.forEach((s) => { s.values = s.values.map((v) => v * f); });
  out.errorUnit = unit;
  out.fleet = runs.some((r) => r.drones.length > 1);
  out.race = ep.world.gates.length > 0;
  return out;
}

function niceTicks(lo, hi, count = 4) {
  const step0 = (hi - lo) / count, mag = 10 ** Math.floor(Math.log10(step0));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= step0);
  const ticks = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) ticks.push(v);
  return ticks;
}

function linePlot(canvas, title, series, dt, t, T) {
  const ctx = canvas.getContext("2d"), W = canvas.width, H = canvas.height;
  const m = { l: 52, r: 8, t: 16, b: 22 };
  ctx.clearRect(0, 0, W, H);
  ctx.font = "11px sans-serif";
  ctx.fillStyle = "#222";
  ctx.fillText(title, m.l, 11);
  if (!series.length) { ctx.fillText("no data", W / 2 - 20, H / 2); return; }
  const all = series.flatMap((s) => s.values);
  let lo = Math.min(...all), hi = Math.max(...all);
  if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
  const pad = 0.05 * (hi - lo);
  lo -= pad; hi += pad;
  const X = (x) => m.l + ((W - m.l - m.r) * x) / Math.max(T, dt);
  const Y = (v) => H - m.b - ((H - m.t - m.b) * (v - lo)) / (hi - lo);
  ctx.strokeStyle = "#ddd";
  ctx.fillStyle = "#555";
  ctx.lineWidth = 1;
  for (const v of niceTicks(lo, hi)) {
    ctx.beginPath(); ctx.moveTo(m.l, Y(v)); ctx.lineTo(W - m.r, Y(v)); ctx.stroke();
    ctx.fillText(Number(v.toPrecision(3)).toString(), 4, Y(v) + 4);
  }
  ctx.textAlign = "center";
  for (const x of niceTicks(0, Math.max(T, dt), 6)) {
    ctx.fillText(`${Number(x.toPrecision(3))} s`, Math.min(X(x), W - 16), H - 6);
  }
  ctx.textAlign = "start";
  for (const s of series) {
    ctx.strokeStyle = s.color;
    ctx.setLineDash(s.dash);
    ctx.beginPath();
    s.values.forEach((v, i) => (i ? ctx.lineTo(X(i * dt), Y(v)) : ctx.moveTo(X(0), Y(v))));
    ctx.stroke();
  }
  ctx.setLineDash([]);
  ctx.strokeStyle = "#000";
  ctx.beginPath(); ctx.moveTo(X(t), m.t); ctx.lineTo(X(t), H - m.b); ctx.stroke();
}

export function drawPlots(p, canvases, t, T) {
  if (!p) return;
  const what = p.race ? "distance to the next gate" : p.fleet ? "distance to own target (drone 0 —, 1 - -, 2 ···, 3 -·)" : "distance to target";
  const drone0 = p.fleet ? " of drone 0" : "";
  linePlot(canvases.error, `${what} [${p.errorUnit}]`, p.error, p.dt, t, T);
  linePlot(canvases.attitude, `attitude${drone0} [deg]: roll —, pitch - -, yaw ···`, p.attitude, p.dt, t, T);
  linePlot(canvases.rotor, `rotor commands${drone0} [rad/s]: rotor 1 —, 2 - -, 3 ···, 4 -·`, p.rotor, p.dt, t, T);
}
