// quadgym flight report viewer (three.js). Data schema: quadgym/report/scene.py, docs/report.md.
// World data is NED metres (x north, y east, z down), drawn east-north-up: (e, n, u) = (y, x, -z).
// NED -> ENU is the proper rotation M = [[0,1,0],[1,0,0],[0,0,-1]], so a body-to-world
// quaternion (q0, q1, q2, q3) becomes (q0, M q_vec) = (q0, q2, q1, -q3) and a body point
// b (front-right-down) is drawn at M b = (b_y, b_x, -b_z).

const statusEl = document.getElementById("status");
window.addEventListener("error", (e) => { statusEl.textContent = "error: " + e.message; });

async function inflate(id) {
  const b64 = document.getElementById(id).textContent.trim();
  const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  return await new Response(stream).text();
}
const moduleUrl = (src) => URL.createObjectURL(new Blob([src], { type: "text/javascript" }));

async function loadModules() {
  // three.js, its orbit controls and the viewer's modules (world.js, plots.js, tables.js), each
  // importing "three" from the inlined build.
  const core = moduleUrl(await inflate("three-core"));
  const main = moduleUrl((await inflate("three-module")).replaceAll("./three.core.min.js", core));
  const load = async (id) =>
    import(moduleUrl((await inflate(id)).replaceAll(/from ["']three["']/g, `from '${main}'`)));
  const [THREE, orbit, world, plots, tables] = await Promise.all([import(main),
    load("three-orbit"), load("viewer-world"), load("viewer-plots"), load("viewer-tables")]);
  return { THREE, OrbitControls: orbit.OrbitControls, W: world, P: plots, T: tables };
}

const DATA = JSON.parse(await inflate("report-data"));
const { THREE, OrbitControls, W, P, T } = await loadModules();
const { enu, enuQuat, line, material } = W;
const $ = (id) => document.getElementById(id);
const V = DATA.vehicle;
const GROUND_U = -(DATA.world?.ground_z_m ?? 0);
const S = { cell: 0, episode: 0, agents: new Set(DATA.agents.map((_, i) => i)),
            mode: "overlay", t: 0, T: 0, playing: false, speed: 1 };
let views = [];
let plotData = null;

const { fmtLength, el } = T;
const agentTag = T.agentTagger(DATA.agents);
const agentIndex = new Map(DATA.agents.map((a, i) => [a.name, i]));

// ------------------------------------------------------------------ drones
function makeVehicle(color, scale) {
  const g = new THREE.Group(), L = V.arm_length_m, up = new THREE.Vector3(0, 1, 0);
  const hubs = V.arm_angles_rad.map((a) => new THREE.Vector3(L * Math.sin(a), L * Math.cos(a), 0));
  hubs.forEach((hub, i) => {
    const arm = new THREE.Mesh(new THREE.CylinderGeometry(0.05 * L, 0.05 * L, L, 8),
                               material(i === 0 ? 0xd62728 : 0x333333));
    arm.position.copy(hub).multiplyScalar(0.5);
    arm.quaternion.setFromUnitVectors(up, hub.clone().normalize());
    const disc = new THREE.Mesh(new THREE.CircleGeometry(V.rotor_radius_m, 24),
      new THREE.MeshBasicMaterial({ color, transparent: true, opacity: 0.45, side: THREE.DoubleSide }));
    disc.position.set(hub.x, hub.y, 0.08 * L);
    g.add(arm, disc);
  });
  const body = new THREE.Mesh(new THREE.BoxGeometry(0.3 * L, 0.3 * L, 0.12 * L), material(color));
  g.add(body);
  g.scale.setScalar(scale);
  g.userData.front = hubs[0];
  return g;
}

function episodeBounds(ep) {
  const box = new THREE.Box3();
  for (const run of ep.runs) {
    for (const arr of [run.target, ...run.drones.flatMap((d) => [d.p, d.t])]) {
      if (arr) for (let i = 0; i < arr.length / 3; i++) box.expandByPoint(enu(arr, i));
    }
  }
  const w = ep.world;
  for (const arr of [w.waypoints, w.path]) for (let i = 0; i < arr.length / 3; i++) box.expandByPoint(enu(arr, i));
  for (const o of [...w.gates, ...w.obstacles, ...(w.pads ?? [])]) box.expandByPoint(enu(o.centre_m, 0));
  return box;  // the flight and its world, not the ground: the camera frames what matters
}

const gridCell = (span) => (span <= 8 ? 0.5 : span <= 40 ? 1 : 5);  // ground squares, m

function addGround(scene, span, centre) {
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.5));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(1, -2, 3);
  scene.add(sun);
  const cell = gridCell(span), size = cell * Math.ceil((2 * span + 2) / cell);
  const grid = new THREE.GridHelper(size, Math.round(size / cell), 0x999999, 0xcccccc);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(Math.round(centre.x), Math.round(centre.y), GROUND_U);
  scene.add(grid);
}

function addRun(scene, run, span, scale) {
  const color = new THREE.Color(DATA.agents[run.agent].color);
  return run.drones.map((d, index) => {
    const pts = Array.from({ length: run.n }, (_, i) => enu(d.p, i));
    const trail = line(pts, color);
    const shadow = line(pts.map((p) => new THREE.Vector3(p.x, p.y, GROUND_U)), 0xaaaaaa);
    const drop = line([new THREE.Vector3(), new THREE.Vector3()], 0x666666, { opacity: 0.6 });
    const vehicle = makeVehicle(color, scale);
    // A fleet's drone flies to its own target (d.t), joined to it by a thin line.
    const targetData = d.t ?? (index === 0 ? run.target : null);
    const target = new THREE.Mesh(new THREE.SphereGeometry(0.015 * span, 12, 6),
                                  material(d.t ? color : W.COLORS.waypoint, { transparent: true, opacity: 0.6 }));
    const link = d.t ? line([new THREE.Vector3(), new THREE.Vector3()], color, { opacity: 0.35 }) : null;
    scene.add(trail, shadow, drop, vehicle);
    if (targetData) scene.add(target);
    if (link) scene.add(link);
    return { run, index, d, trail, shadow, drop, vehicle, target, targetData, link, k: 0 };
  });
}

// ------------------------------------------------------------------ scene and camera
const view = $("view");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setScissorTest(true);
view.prepend(renderer.domElement);
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1e4);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
controls.addEventListener("change", () => render());

const currentCell = () => DATA.cells[S.cell];
const currentEpisode = () => currentCell().episodes[S.episode];

function buildViews() {
  for (const v of views) {
    v.scene.traverse((o) => { o.geometry?.dispose(); o.material?.map?.dispose(); o.material?.dispose(); });
  }
  views = [];
  const ep = currentEpisode();
  const labels = $("view-labels");
  labels.replaceChildren();
  if (!ep) {  // a cell whose flights were not recorded (see the notes at the bottom)
    plotData = null;
    for (const c of document.querySelectorAll("#plots canvas")) c.getContext("2d").clearRect(0, 0, c.width, c.height);
    $("run-status").textContent = "no flights recorded for this cell";
    render();
    return;
  }
  const runs = ep.runs.filter((r) => S.agents.has(r.agent));
  const groups = S.mode === "overlay" ? [runs] : runs.map((r) => [r]);
  const box = episodeBounds(ep), centre = box.getCenter(new THREE.Vector3());
  const span = Math.max(box.getSize(new THREE.Vector3()).length(), 1.5);
  const scale = Math.max(1, span / 20 / V.arm_length_m);  // visible in large scenes
  views = groups.map((g) => {
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0xffffff);
    addGround(scene, span, centre);
    const world = W.addWorld(scene, ep, span, GROUND_U);
    return { scene, world, drones: g.flatMap((r) => addRun(scene, r, span, scale)), scale };
  });
  groups.forEach((g, i) => {
    const div = el("div");
    div.style.left = `${(100 * i) / groups.length}%`;
    g.forEach((r) => div.append(agentTag(r.agent), " "));
    if (i === 0) div.append(`(ground squares ${gridCell(span)} m; front arm red)`);
    labels.append(div);
  });
  S.T = Math.max(0, ...ep.runs.map((r) => (r.n - 1) * ep.dt_s));
  $("slider").max = S.T;
  $("slider").step = ep.dt_s;
  camera.position.copy(centre).add(new THREE.Vector3(-0.45, -1.0, 0.6).multiplyScalar(1.25 * span));
  controls.target.copy(centre);
  controls.update();
  plotData = P.buildPlotData(ep, runs, DATA.agents);
  setTime(Math.min(S.t, S.T));
}

function resize() {
  renderer.setSize(view.clientWidth, view.clientHeight);
  render();
}
window.addEventListener("resize", resize);

function render() {
  const w = view.clientWidth, h = view.clientHeight, n = Math.max(views.length, 1);
  const vw = Math.floor(w / n);
  renderer.setScissor(0, 0, w, h);
  renderer.setClearColor(0xffffff);
  renderer.clear();
  views.forEach((v, i) => {
    renderer.setViewport(i * vw, 0, vw, h);
    renderer.setScissor(i * vw, 0, vw, h);
    camera.aspect = vw / h;
    camera.updateProjectionMatrix();
    renderer.render(v.scene, camera);
  });
}

// ------------------------------------------------------------------ time
function setTime(t) {
  const ep = currentEpisode();
  S.t = Math.min(Math.max(t, 0), S.T);
  $("slider").value = S.t;
  $("clock").textContent = `t = ${S.t.toFixed(2)} s / ${S.T.toFixed(2)} s`;
  const errors = new Map();  // run -> distances of its drones to their targets
  for (const v of views) {
    for (const dr of v.drones) {
      const { run, d } = dr, k = Math.min(Math.floor(S.t / ep.dt_s + 1e-6), run.n - 1);
      dr.k = k;
      const p = enu(d.p, k);
      dr.vehicle.position.copy(p);
      dr.vehicle.quaternion.copy(enuQuat(d.q, k));
      dr.trail.geometry.setDrawRange(0, k + 1);
      dr.shadow.geometry.setDrawRange(0, k + 1);
      dr.drop.geometry.setFromPoints([p, new THREE.Vector3(p.x, p.y, GROUND_U)]);
      if (!dr.targetData) continue;
      dr.target.position.copy(enu(dr.targetData, k));
      dr.link?.geometry.setFromPoints([p, dr.target.position]);
      if (!errors.has(run)) errors.set(run, []);
      errors.get(run).push(p.distanceTo(dr.target.position));
    }
    const ref = v.drones[0];
    W.styleWorld(v.world, ref?.run.progress ? ref.run.progress[ref.k] : null);
  }
  $("run-status").textContent = [...errors].map(([run, e]) => runLine(ep, run, e)).join("\n");
  P.drawPlots(plotData, canvases, S.t, S.T);
  render();
}

const canvases = { error: $("plot-error"), attitude: $("plot-attitude"), rotor: $("plot-rotor") };

function runLine(ep, run, errors) {
  // One status line per run: distance to the target (a fleet: its worst drone), progress, end.
  const k = Math.min(Math.floor(S.t / ep.dt_s + 1e-6), run.n - 1), w = ep.world;
  const err = errors.length > 1 ? `max |e| of ${errors.length} drones = ` : "|e| = ";
  let text = `${DATA.agents[run.agent].label.padEnd(14)} ${err}${fmtLength(Math.max(...errors)).padStart(9)}`;
  if (run.progress && w.gates.length) text += `  gates ${run.progress[k]}/${w.gates.length * (w.laps ?? 1)}`;
  else if (run.progress && w.waypoints.length > 3) text += `  waypoints ${run.progress[k]}/${w.waypoints.length / 3}`;
  if (k >= run.n - 1) text += `  ended: ${run.reason} (${run.success ? "success" : "no success"})`;
  return text;
}

let last = null;
function tick(now) {
  if (!S.playing) { last = null; return; }
  if (last !== null) setTime(S.t + ((now - last) / 1000) * S.speed);
  last = now;
  if (S.t >= S.T) { setPlaying(false); return; }
  requestAnimationFrame(tick);
}
function setPlaying(on) {
  if (on && S.t >= S.T) setTime(0);
  S.playing = on;
  $("play").textContent = on ? "pause" : "play";
  if (on) requestAnimationFrame(tick);
}

// ------------------------------------------------------------------ tables
function heatmaps() {
  const box = $("heatmaps");
  box.replaceChildren(...T.heatmaps(DATA, agentTag, selectCell));
}

function cellInfo() {
  const cell = currentCell();
  $("cell-title").textContent = cell.label ? `cell ${cell.index}: ${cell.label}` : "nominal condition";
  $("cell-title").dataset.cell = cell.index;
  const table = el("table", { id: "episode-table" });
  const head = el("tr");
  head.append(el("th", {}, "episode"), ...DATA.agents.map((_, i) => { const th = el("th"); th.append(agentTag(i)); return th; }));
  table.append(head);
  cell.episodes.forEach((ep, e) => {
    const tr = el("tr", { "data-episode": ep.index });
    tr.append(el("td", {}, `#${ep.index}`));
    for (let i = 0; i < DATA.agents.length; i++) {
      const r = ep.runs.find((x) => x.agent === i);
      tr.append(el("td", { class: "name" }, r ? `${r.reason}, ${fmtLength(r.final_error_m)}` : "-"));
    }
    tr.style.cursor = "pointer";
    tr.addEventListener("click", () => selectEpisode(e));
    table.append(tr);
  });
  $("cell-episodes").replaceChildren(table);
  const rows = DATA.rows.filter((r) => r.cell_index === cell.index);
  $("metrics").replaceChildren(el("h2", {}, "metrics (metrics.json rows of this cell, all episodes)"), T.metricsTable(rows, agentTag, agentIndex));
  for (const td of document.querySelectorAll("td.cell")) td.classList.toggle("selected", Number(td.dataset.cell) === cell.index);
}

// ------------------------------------------------------------------ selection
function selectEpisode(e) {
  S.episode = e;
  $("episode-select").value = String(e);
  buildViews();
}
function selectCell(index) {
  S.cell = DATA.cells.findIndex((c) => c.index === index);
  $("cell-select").value = String(S.cell);
  const sel = $("episode-select");
  sel.replaceChildren(...currentCell().episodes.map((ep, e) =>
    el("option", { value: String(e) }, `#${ep.index} (seeded start ${ep.index})`)));
  cellInfo();
  selectEpisode(0);
}

function setUp() {
  $("subtitle").textContent = DATA.subtitle || "";
  $("cell-select").append(...DATA.cells.map((c, i) => el("option", { value: String(i) }, c.label || "nominal")));
  $("cell-select").disabled = DATA.cells.length < 2;
  for (const [i] of DATA.agents.entries()) {
    const box = el("input", { type: "checkbox", "data-agent": i });
    box.checked = true;
    box.addEventListener("change", () => { box.checked ? S.agents.add(i) : S.agents.delete(i); buildViews(); });
    const label = el("label");
    label.append(box, agentTag(i));
    $("agents").append(label);
  }
  $("cell-select").addEventListener("change", (e) => selectCell(DATA.cells[Number(e.target.value)].index));
  $("episode-select").addEventListener("change", (e) => selectEpisode(Number(e.target.value)));
  $("mode-select").addEventListener("change", (e) => { S.mode = e.target.value; buildViews(); });
  $("speed").addEventListener("change", (e) => { S.speed = Number(e.target.value); });
  $("play").addEventListener("click", () => setPlaying(!S.playing));
  $("slider").addEventListener("input", (e) => setTime(Number(e.target.value)));
  $("notes").textContent = (DATA.notes || []).join(" ");
  heatmaps();
  renderer.setSize(view.clientWidth, view.clientHeight);
  selectCell(DATA.cells[0].index);
}

function state() {
  return {
    cell: currentCell().index, episode: currentEpisode()?.index ?? null, t: S.t, T: S.T, mode: S.mode,
    views: views.map((v) => ({
      drones: v.drones.map((dr) => {
        dr.vehicle.updateMatrixWorld(true);
        const front = dr.vehicle.localToWorld(dr.vehicle.userData.front.clone());
        return { agent: dr.run.agent, drone: dr.index, k: dr.k, scale: v.scale,
                 position_enu: dr.vehicle.position.toArray(), front_enu: front.toArray(),
                 target_enu: dr.targetData ? dr.target.position.toArray() : null,
                 progress: dr.run.progress ? dr.run.progress[dr.k] : null };
      }),
      objects: v.scene.children.map((o) => o.userData.kind).filter(Boolean),
      world: W.worldState(v.world),
    })),
  };
}

setUp();
window.quadgymReport = { state, setTime, selectCell, data: DATA };
statusEl.dataset.ready = "1";
statusEl.textContent = `quadgym report, three.js r${THREE.REVISION}`;
