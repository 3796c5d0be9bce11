// quadgym flight report: units people read, the metrics table and the grid heatmaps (DOM).
// Keys and definitions: metrics.json, docs/evaluation.md.

export function fmtLength(m) {
  if (m === null || m === undefined || !isFinite(m)) return "n/a";
  const a = Math.abs(m);
  if (a < 0.01) return (m * 1000).toPrecision(3) + " mm";
  if (a < 1) return (m * 100).toPrecision(3) + " cm";
  return m.toPrecision(3) + " m";
}

export function fmtMetric(key, v) {
  if (v === null || v === undefined) return "n/a";
  if (typeof v !== "number") return String(v);
  if (key.endsWith("_rate")) return (100 * v).toFixed(0) + " %";
  if (key.endsWith("_rad_s")) return v.toFixed(1) + " rad/s";
  if (key.endsWith("_m_s")) return v.toFixed(2) + " m/s";
  if (key.endsWith("_m")) return fmtLength(v);
  if (key.endsWith("_s")) return v.toFixed(2) + " s";
  if (key.endsWith("_deg")) return v.toFixed(1) + "°";
  if (key.endsWith("_pct")) return v.toFixed(1) + " %";
  return Number.isInteger(v) ? String(v) : v.toPrecision(3);
}

const METRICS = {  // metrics.json key: column heading (a table shows the keys its rows have)
  episodes: "episodes", success_rate: "success", crash_rate: "crash",
  final_error_median_m: "final error median", final_error_p95_m: "final error p95",
  rms_error_mean_m: "RMS error mean", settling_time_median_s: "settling time median",
  overshoot_median_pct: "overshoot median", max_tilt_max_deg: "max tilt",
  effort_mean: "effort mean |a|²", rotor_dev_rms_rad_s: "rotor dev. RMS",
  waypoints_reached_mean: "waypoints reached", waypoint_time_median_s: "waypoint time median",
  tracking_rms_mean_m: "tracking RMS", tracking_max_mean_m: "tracking max",
  tracking_lag_mean_s: "tracking lag",
  touchdown_speed_median_m_s: "touchdown sink median", touchdown_offset_median_m: "touchdown offset median",
  completion_mean: "race completed", gates_passed_mean: "gates passed mean",
  lap_time_median_s: "lap time median", min_clearance_median_m: "clearance median",
  max_speed_median_m_s: "max speed median",
  drones_per_episode: "drones", collision_mean: "collided", min_separation_median_m: "min separation median",
  time_to_complete_median_s: "time to complete median", path_length_ratio_mean: "path / straight line",
};

export const el = (tag, attrs = {}, text = "") => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
};

export function agentTagger(agents) {
  // A colour swatch and the short label, the full name as tooltip.
  return (i) => {
    const a = agents[i], span = el("span", { title: a.name });
    const sw = el("span", { class: "swatch" });
    sw.style.background = a.color;
    span.append(sw, a.label);
    return span;
  };
}

export function metricsTable(rows, agentTag, agentIndex) {
  const keys = Object.keys(METRICS).filter((k) => rows.some((r) => r[k] !== undefined));
  const table = el("table", { class: "metrics" });
  const head = el("tr");
  head.append(el("th", {}, "agent"), ...keys.map((k) => el("th", { title: k }, METRICS[k])), el("th", {}, "episode ends"));
  table.append(head);
  for (const r of rows) {
    const tr = el("tr"), name = el("td", { class: "name" });
    name.append(agentTag(agentIndex.get(r.agent)));
    tr.append(name, ...keys.map((k) => el("td", {}, fmtMetric(k, r[k]))));
    const ends = Object.entries(r.reasons || {}).filter(([, v]) => v).map(([k, v]) => `${k} ${v}`);
    tr.append(el("td", { class: "name" }, ends.join(", ")));
    table.append(tr);
  }
  return table;
}

function cellColor(rate) {
  if (rate === null || rate === undefined) return "#eee";
  return `hsl(${Math.round(120 * rate)}, 65%, 72%)`;
}

export function heatmaps(data, agentTag, onCell) {
  // The grid's heatmaps (one per agent): success rate and median final error per cell.
  const g = data.grid;
  if (!g || !g.axes.length) return [];
  const wrap = el("div", { class: "heatmaps" });
  const [a0, a1] = g.axes.length === 2 ? g.axes : [null, g.axes[0]];
  data.agents.forEach((agent, ai) => {
    const rows = data.rows.filter((r) => r.agent === agent.name);
    const table = el("table", { class: "heatmap" });
    const cap = el("caption");
    cap.append(agentTag(ai));
    const head = el("tr");
    head.append(el("th", {}, a0 ? `${a0.param} \\ ${a1.param}` : a1.param), ...a1.values.map((v) => el("th", {}, String(v))));
    table.append(cap, head);
    const rowValues = a0 ? [...a0.values].reverse() : [null];
    for (const v0 of rowValues) {
      const tr = el("tr");
      tr.append(el("th", {}, a0 ? String(v0) : "value"));
      for (const v1 of a1.values) {
        const r = rows.find((x) => x.cell[a1.param] === v1 && (!a0 || x.cell[a0.param] === v0));
        const td = el("td", { class: "cell", "data-cell": r ? r.cell_index : -1 });
        td.style.background = cellColor(r?.success_rate);
        td.textContent = r ? `${fmtMetric("success_rate", r.success_rate)}\n${fmtLength(r.final_error_median_m)}` : "n/a";
        td.style.whiteSpace = "pre";
        if (r) td.addEventListener("click", () => onCell(r.cell_index));
        tr.append(td);
      }
      table.append(tr);
    }
    wrap.append(table);
  });
  const title = "grid: success rate and median final error per cell (click a cell to show its episodes)";
  return [el("h2", {}, title), wrap];
}
