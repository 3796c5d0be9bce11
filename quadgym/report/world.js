// quadgym flight report: the world of an episode (waypoints, paths, race gates, obstacles,
// landing pads) and its look over time. Schema: quadgym/report/scene.py, docs/report.md.
// Data is NED metres drawn east-north-up as in viewer.js: (e, n, u) = (y, x, -z), and a
// NED rotation quaternion (q0, q1, q2, q3) becomes (q0, q2, q1, -q3).
import * as THREE from "three";

export const enu = (a, i) => new THREE.Vector3(a[3 * i + 1], a[3 * i], -a[3 * i + 2]);
export const enuQuat = (q, i) =>
  new THREE.Quaternion(q[4 * i + 2], q[4 * i + 1], -q[4 * i + 3], q[4 * i]);
export const material = (color, opts = {}) => new THREE.MeshLambertMaterial({ color, ...opts });
export const COLORS = {
  waypoint: 0x2ca02c, ahead: 0x8c8c8c, gate: 0xff7f0e, passed: 0x2ca02c, later: 0xffbb78,
  obstacle: 0x8c564b, pad: 0x9467bd, route: 0xd6a36b,
};

export function line(points, color, opts = {}) {
  const geo = new THREE.BufferGeometry().setFromPoints(points);
  const mat = opts.dashed
    ? new THREE.LineDashedMaterial({ color, dashSize: opts.dash, gapSize: opts.dash })
    : new THREE.LineBasicMaterial({ color, transparent: !!opts.opacity, opacity: opts.opacity ?? 1 });
  const obj = new THREE.Line(geo, mat);
  if (opts.dashed) obj.computeLineDistances();
  return obj;
}

function label(text, size) {
  // A number that always faces the camera (a sprite with a canvas texture).
  const canvas = document.createElement("canvas");
  canvas.width = canvas.height = 64;
  const ctx = canvas.getContext("2d");
  ctx.font = "bold 44px sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.lineWidth = 6;
  ctx.strokeStyle = "#ffffff";
  ctx.strokeText(text, 32, 34);
  ctx.fillStyle = "#333333";
  ctx.fillText(text, 32, 34);
  const map = new THREE.CanvasTexture(canvas);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map, depthTest: false }));
  sprite.scale.set(size, size, 1);
  sprite.userData.label = text;
  return sprite;
}

export function gateQuaternion(yaw, pitch) {
  // Rz(yaw) Ry(pitch) (geometry/shapes.py) = (cz cp, -sz sp, cz sp, sz cp), drawn in ENU.
  const cz = Math.cos(yaw / 2), sz = Math.sin(yaw / 2), cp = Math.cos(pitch / 2), sp = Math.sin(pitch / 2);
  return new THREE.Quaternion(cz * sp, -sz * sp, -sz * cp, cz * cp);
}

function makeGate(gate, index, size) {
  // The 4 bars of geometry.shapes.frame_bars in the gate frame (x along the normal, y right,
  // z down): top and bottom span the outer width, the sides fill the opening height.
  const [w, h] = gate.inner_m, f = gate.frame_m, d = gate.depth_m ?? 0.5 * f;
  const g = new THREE.Group(), mat = material(COLORS.gate);
  const bars = [[[0, 0, -(h + f) / 2], [d, w + 2 * f, f]], [[0, 0, (h + f) / 2], [d, w + 2 * f, f]],
                [[0, -(w + f) / 2, 0], [d, f, h]], [[0, (w + f) / 2, 0], [d, f, h]]];
  const meshes = bars.map(([[x, y, z], [sx, sy, sz]]) => {
    const bar = new THREE.Mesh(new THREE.BoxGeometry(sy, sx, sz), mat);  // local ENU: (y, x, -z)
    bar.position.set(y, x, -z);
    g.add(bar);
    return bar;
  });
  g.position.copy(enu(gate.centre_m, 0));
  g.quaternion.copy(gateQuaternion(gate.yaw_rad, gate.pitch_rad ?? 0));
  g.userData.kind = "gate";
  const tag = label(String(index + 1), size);
  tag.position.copy(g.position).add(new THREE.Vector3(0, 0, h / 2 + f + 0.6 * size));
  return { index, group: g, bars: meshes, mat, tag, status: "unknown" };
}

function makeObstacle(o) {
  const mat = material(COLORS.obstacle, { transparent: true, opacity: 0.85 });
  let mesh;
  if (o.kind === "cylinder") {
    mesh = new THREE.Mesh(new THREE.CylinderGeometry(o.radius_m, o.radius_m, o.height_m, 24), mat);
    mesh.rotation.x = Math.PI / 2;
  } else {
    const [sn, se, sd] = o.size_m;
    mesh = new THREE.Mesh(new THREE.BoxGeometry(se, sn, sd), mat);
    mesh.rotation.z = -o.yaw_rad;
  }
  mesh.position.copy(enu(o.centre_m, 0));
  mesh.userData.kind = o.kind;
  return mesh;
}

function makePad(pad, groundU) {
  const disc = new THREE.Mesh(new THREE.CircleGeometry(pad.radius_m, 48),
    new THREE.MeshBasicMaterial({ color: COLORS.pad, transparent: true, opacity: 0.7, side: THREE.DoubleSide }));
  const c = enu(pad.centre_m, 0);
  disc.position.set(c.x, c.y, Math.max(c.z, groundU) + 0.002);
  disc.userData.kind = "pad";
  return disc;
}

function makeWaypoint(p, index, radius, groundU) {
  const mat = material(COLORS.waypoint);
  const mesh = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 8), mat);
  mesh.position.copy(p);
  mesh.userData.kind = "waypoint";
  const drop = line([p, new THREE.Vector3(p.x, p.y, groundU)], COLORS.waypoint, { opacity: 0.4 });
  return { index, mesh, mat, drop, status: "target" };
}

export function addWorld(scene, ep, span, groundU) {
  // Returns the handle that styleWorld and worldState read.
  const w = ep.world, h = { gates: [], waypoints: [], obstacles: [], pads: [], labels: [],
                            laps: w.laps ?? 1 };
  const pts = Array.from({ length: w.waypoints.length / 3 }, (_, i) => enu(w.waypoints, i));
  h.waypoints = pts.map((p, i) => makeWaypoint(p, i, 0.025 * span, groundU));
  for (const wp of h.waypoints) scene.add(wp.mesh, wp.drop);
  if (pts.length > 1) scene.add(line(pts, COLORS.waypoint, { opacity: 0.5 }));
  if (w.path.length) {
    const path = Array.from({ length: w.path.length / 3 }, (_, i) => enu(w.path, i));
    const color = w.gates.length ? COLORS.route : COLORS.waypoint;  // a race: the gate order
    scene.add(line(path, color, { dashed: true, dash: 0.02 * span }));
  }
  h.gates = w.gates.map((g, i) => makeGate(g, i, 0.05 * span));
  for (const g of h.gates) { scene.add(g.group, g.tag); h.labels.push(g.tag); }
  h.obstacles = w.obstacles.map(makeObstacle);
  h.pads = (w.pads ?? []).map((p) => makePad(p, groundU));
  for (const o of [...h.obstacles, ...h.pads]) scene.add(o);
  return h;
}

export function styleWorld(h, progress) {
  // progress: waypoints reached / gates passed (all laps) of the view's first run, or null.
  h.waypoints.forEach((wp) => {
    wp.status = progress == null ? "target" : wp.index < progress ? "reached"
      : wp.index === progress ? "current" : "ahead";
    wp.mat.color.setHex(wp.status === "ahead" ? COLORS.ahead : COLORS.waypoint);
    wp.mat.wireframe = wp.status === "ahead";
    wp.mesh.scale.setScalar({ current: 1.5, reached: 0.7 }[wp.status] ?? 1);
  });
  const G = h.gates.length, total = G * h.laps;
  for (const g of h.gates) {
    if (progress == null) g.status = "unknown";
    else if (progress >= total) g.status = "passed";
    else {
      const inLap = progress % G;
      g.status = g.index < inLap ? "passed" : g.index === inLap ? "next" : "later";
    }
    g.mat.color.setHex({ passed: COLORS.passed, later: COLORS.later }[g.status] ?? COLORS.gate);
  }
}

const arr = (v) => v.toArray().map((x) => Math.round(x * 1e6) / 1e6);

export function worldState(h) {
  // What was drawn, in world ENU (the page's test reads it).
  const at = (o) => arr(o.getWorldPosition(new THREE.Vector3()));
  return {
    gates: h.gates.map((g) => {
      g.group.updateMatrixWorld(true);
      return { index: g.index, status: g.status, label: g.tag.userData.label, centre_enu: arr(g.group.position),
               bars: g.bars.map((b) => ({ centre_enu: at(b), size_enu: [b.geometry.parameters.width,
                 b.geometry.parameters.height, b.geometry.parameters.depth] })) };
    }),
    obstacles: h.obstacles.map((o) => ({ kind: o.userData.kind, centre_enu: arr(o.position),
                                         ...o.geometry.parameters })),
    waypoints: h.waypoints.map((wp) => ({ index: wp.index, status: wp.status,
                                          position_enu: arr(wp.mesh.position) })),
    pads: h.pads.map((p) => ({ centre_enu: arr(p.position), radius_m: p.geometry.parameters.radius })),
  };
}
