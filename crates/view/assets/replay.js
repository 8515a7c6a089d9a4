// The replay of one softgrasp run. Every pose comes placed from the page's data (computed by
// the simulator's forward kinematics); this script only draws them and plays them back.
// URL hash: `#t=0.3` opens at that time; `&test` reports to <body data-status data-errors
// data-fault-marker data-frame> once the frame is drawn (the browser test reads it).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('replay-data').textContent);
const F = data.frames;
const count = F.t.length;
const t0 = F.t[0];
const t1 = F.t[count - 1];
const FINGER_COLORS = [0x1f77b4, 0x2ca02c, 0x9467bd, 0x8c564b, 0xe377c2, 0x17becf, 0xbcbd22, 0x7f7f7f];
const fingerColor = (i) => FINGER_COLORS[i % FINGER_COLORS.length];
const FAULT_COLOR = 0xc0152f;

const $ = (id) => document.getElementById(id);
const canvas = $('scene');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f6f8);
const camera = new THREE.PerspectiveCamera(35, 1, 0.005, 500);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;
scene.add(new THREE.HemisphereLight(0xffffff, 0x9aa6b2, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(2, -3, 5);
scene.add(sun);

const setPose = (object, p, offset = 0) => {
  object.position.set(p[offset], p[offset + 1], p[offset + 2]);
  object.quaternion.set(p[offset + 3], p[offset + 4], p[offset + 5], p[offset + 6]).normalize();
};

// The robot: one group per body, placed per frame; parts keep their pose in their body (or
// the world, in the robot's group).
const robot = new THREE.Group();
scene.add(robot);
const bodyCount = F.bodies[0].length / 7;
const bodies = Array.from({ length: bodyCount }, () => {
  const group = new THREE.Group();
  robot.add(group);
  return group;
});
const bodyGroup = (b) => (b === null || b === undefined ? robot : bodies[b]);

const zUp = (geometry) => geometry.rotateX(Math.PI / 2);
function geometryOf(shape) {
  switch (shape.kind) {
    case 'box': return new THREE.BoxGeometry(...shape.size);
    case 'cylinder': return zUp(new THREE.CylinderGeometry(shape.radius, shape.radius, shape.length, 24));
    case 'capsule': return zUp(new THREE.CapsuleGeometry(shape.radius, shape.length, 8, 16));
    case 'sphere': return new THREE.SphereGeometry(shape.radius, 24, 16);
    case 'mesh': return meshGeometry(shape.mesh);
    default: return null;
  }
}
// Each mesh file's geometry, built once and shared by the parts that draw it (scaled per part).
const meshGeometries = new Map();
function meshGeometry(index) {
  if (!meshGeometries.has(index)) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(data.meshes[index], 3));
    g.computeVertexNormals();
    meshGeometries.set(index, g);
  }
  return meshGeometries.get(index);
}
const skeletonMaterial = new THREE.MeshStandardMaterial({ color: 0x7d8ea3, metalness: 0.2, roughness: 0.6 });
for (const part of data.parts) {
  let object;
  if (part.shape.kind === 'axes') {
    object = new THREE.AxesHelper(part.shape.size);
  } else {
    const material = part.color
      ? new THREE.MeshStandardMaterial({
        color: new THREE.Color(part.color[0], part.color[1], part.color[2]),
        transparent: part.color[3] < 1, opacity: part.color[3], roughness: 0.6 })
      : skeletonMaterial;
    object = new THREE.Mesh(geometryOf(part.shape), material);
  }
  setPose(object, part.pose);
  if (part.shape.kind === 'mesh') object.scale.set(...part.shape.scale);
  bodyGroup(part.body).add(object);
}

// Fingertips: hemispheres, pole along the link's z.
for (const [i, tip] of data.fingertips.entries()) {
  const geometry = zUp(new THREE.SphereGeometry(tip.radius, 32, 16, 0, 2 * Math.PI, 0, Math.PI / 2));
  const material = new THREE.MeshStandardMaterial({ color: 0xf2a65a, roughness: 0.8, side: THREE.DoubleSide });
  const mesh = new THREE.Mesh(geometry, material);
  const rim = new THREE.Mesh(new THREE.RingGeometry(tip.radius * 0.97, tip.radius, 48),
    new THREE.MeshBasicMaterial({ color: fingerColor(i), side: THREE.DoubleSide }));
  mesh.add(rim);
  setPose(mesh, tip.pose);
  bodyGroup(tip.body).add(mesh);
}

// The object: its faces (pressed ones tinted by their finger), edges and axes.
const faces = data.object.faces;
const corners = faces.flat();
const objectSize = Math.max(...corners.map((c) => Math.hypot(...c)));
const pressedBy = new Map(data.fingertips.map((tip, i) => [tip.face, i]));
function faceGeometry() {
  const positions = [];
  const colors = [];
  const edges = [];
  for (const [k, face] of faces.entries()) {
    const color = new THREE.Color(0xc9d3dd);
    if (pressedBy.has(k)) color.lerp(new THREE.Color(fingerColor(pressedBy.get(k))), 0.55);
    for (let j = 1; j + 1 < face.length; j++) {
      for (const c of [face[0], face[j], face[j + 1]]) { positions.push(...c); colors.push(color.r, color.g, color.b); }
    }
    for (let j = 0; j < face.length; j++) edges.push(...face[j], ...face[(j + 1) % face.length]);
  }
  const solid = new THREE.BufferGeometry();
  solid.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
  solid.setAttribute('color', new THREE.Float32BufferAttribute(colors, 3));
  solid.computeVertexNormals();
  const lines = new THREE.BufferGeometry();
  lines.setAttribute('position', new THREE.Float32BufferAttribute(edges, 3));
  return { solid, lines };
}
const objectGeometry = faceGeometry();
const object = new THREE.Group();
object.add(new THREE.Mesh(objectGeometry.solid, new THREE.MeshStandardMaterial({
  vertexColors: true, transparent: true, opacity: 0.6, side: THREE.DoubleSide, depthWrite: false, roughness: 0.7 })));
object.add(new THREE.LineSegments(objectGeometry.lines, new THREE.LineBasicMaterial({ color: 0x33414f })));
object.add(new THREE.AxesHelper(objectSize * 0.9));
scene.add(object);

// R_d: the object's edges and axes as a ghost at the desired attitude.
const ghost = new THREE.Group();
if (F.desired) {
  ghost.add(new THREE.LineSegments(objectGeometry.lines, new THREE.LineDashedMaterial({
    color: 0x2a9d8f, dashSize: objectSize * 0.08, gapSize: objectSize * 0.05, transparent: true, opacity: 0.8 })));
  ghost.children[0].computeLineDistances();
  const axes = new THREE.AxesHelper(objectSize * 1.15);
  axes.material.transparent = true;
  axes.material.opacity = 0.45;
  ghost.add(axes);
  scene.add(ghost);
}

// Contacts: a dot on the face and the normal force f_i as an arrow into the object.
const forceMax = Math.max(1e-12, ...F.force.flat());
const arrowMax = objectSize * 0.9;
const contacts = data.fingertips.map((tip, i) => {
  const dot = new THREE.Mesh(new THREE.SphereGeometry(tip.radius * 0.09, 16, 12),
    new THREE.MeshBasicMaterial({ color: fingerColor(i), depthTest: false }));
  const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 1, 0xd62728);
  for (const m of [arrow.line.material, arrow.cone.material]) m.depthTest = false;
  dot.renderOrder = arrow.renderOrder = 10;
  const lost = new THREE.Mesh(new THREE.TorusGeometry(tip.radius * 0.45, tip.radius * 0.07, 8, 32),
    new THREE.MeshBasicMaterial({ color: FAULT_COLOR, depthTest: false }));
  lost.renderOrder = 11;
  lost.visible = false;
  scene.add(dot, arrow, lost);
  return { dot, arrow, lost };
});

// The fault event, on the timeline and in the scene from its time on.
const fault = data.fault;
const faultTime = fault ? (fault.phase === 'attitude_control' && fault.time !== null ? fault.time : t0) : null;
const faultFinger = fault && fault.finger ? fault.finger - 1 : null;
// A fault stops the run just after its last row: the timeline reaches the fault's time.
const tEnd = fault ? Math.max(t1, faultTime) : t1;
const marker = $('fault-marker');
if (fault) {
  const where = Math.min(1, Math.max(0, (faultTime - t0) / Math.max(tEnd - t0, 1e-12)));
  marker.style.left = `calc(8px + ${where} * (100% - 16px))`;
  marker.title = `${fault.kind}${fault.finger ? ` (finger ${fault.finger})` : ''} at t = ${faultTime.toFixed(3)} s: ${fault.message}`;
  marker.hidden = false;
  marker.addEventListener('click', () => { pause(); seek(faultTime); });
}
if (data.warnings.length) $('notice').textContent = data.warnings.join('\n');

// Playback.
let current = 0;
let time = t0;
let playing = false;
let speed = 1;
const frameAt = (t) => {
  let lo = 0;
  let hi = count - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (F.t[mid] <= t + 1e-9) lo = mid; else hi = mid - 1;
  }
  return lo;
};
// The bodies, the object and R_d at frame k.
function place(k) {
  for (let b = 0; b < bodyCount; b++) setPose(bodies[b], F.bodies[k], 7 * b);
  setPose(object, F.object[k]);
  if (F.desired) setPose(ghost, F.desired[k]);
}
const centre = new THREE.Vector3();
const contactPoint = new THREE.Vector3();
function showFrame(k) {
  current = k;
  place(k);
  const afterFault = fault !== null && time >= faultTime - 1e-9;
  for (const [i, c] of contacts.entries()) {
    const p = F.contacts[k];
    centre.set(p[6 * i], p[6 * i + 1], p[6 * i + 2]);
    contactPoint.set(p[6 * i + 3], p[6 * i + 4], p[6 * i + 5]);
    const f = F.force[k][i];
    c.dot.position.copy(contactPoint);
    c.dot.visible = f > 0;
    // The force on the object, along the normal through the fingertip centre, its head at the
    // contact point.
    const inward = contactPoint.clone().sub(centre).normalize();
    const length = (arrowMax * f) / forceMax;
    c.arrow.position.copy(contactPoint).addScaledVector(inward, -length);
    c.arrow.setDirection(inward);
    c.arrow.visible = length > 1e-6;
    if (c.arrow.visible) c.arrow.setLength(length, Math.min(length * 0.35, objectSize * 0.25), objectSize * 0.12);
    c.lost.visible = afterFault && faultFinger === i;
    c.lost.position.copy(contactPoint);
    c.lost.lookAt(centre);
  }
  const lines = [`${data.name}   t = ${time.toFixed(3)} s (frame ${F.t[k].toFixed(3)} s)`];
  if (F.attitude_error) lines.push(`attitude error ${F.attitude_error[k].toPrecision(4)} rad`);
  lines.push(`E ${F.energy[k].toPrecision(5)} J`);
  lines.push(F.force[k].map((f, i) => `f${i + 1} ${f.toFixed(3)} N`).join('   '));
  const info = $('info');
  info.textContent = lines.join('\n');
  if (afterFault) {
    const line = document.createElement('div');
    line.className = 'fault';
    line.textContent = `${fault.kind}${fault.finger ? `: finger ${fault.finger}` : ''} at t = ${faultTime.toFixed(3)} s`;
    info.appendChild(line);
  }
  $('clock').textContent = `${time.toFixed(3)} / ${tEnd.toFixed(3)} s`;
}
function seek(t) {
  time = Math.min(tEnd, Math.max(t0, t));
  $('time').value = String(time);
  showFrame(frameAt(time));
  drawCursors();
}
function play() {
  if (time >= tEnd) seek(t0);
  playing = true;
  $('play').textContent = 'Pause';
}
function pause() {
  playing = false;
  $('play').textContent = 'Play';
}
$('time').min = String(t0);
$('time').max = String(tEnd);
$('time').addEventListener('input', (e) => { pause(); seek(Number(e.target.value)); });
$('play').addEventListener('click', () => (playing ? pause() : play()));
$('speed').addEventListener('change', (e) => { speed = Number(e.target.value); });

// The view: looking as `eye` does (a camera only for its axes: x right, y up, z toward the
// viewer), the nearest camera whose field of view, shrunk by MARGIN, holds every drawn piece of
// the robot, the object and R_d (the corners of their bounding boxes) at FIT_FRAMES + 1 frames
// spread over the recording, the first and the last among them.
const eye = new THREE.PerspectiveCamera();
eye.up.set(0, 0, 1);
eye.position.set(1.0, -1.35, 0.75);
eye.lookAt(0, 0, 0);
eye.updateMatrixWorld();
const pieces = [];
for (const root of [robot, object, ghost]) root.traverse((o) => { if (o.geometry) pieces.push(o); });
for (const o of pieces) if (!o.geometry.boundingBox) o.geometry.computeBoundingBox();
const MARGIN = 1.1;
const FIT_FRAMES = Math.min(count - 1, 240);
// The view is refitted as the canvas resizes until the user moves it.
let framed = true;
controls.addEventListener('start', () => { framed = false; });
function resetView() {
  framed = true;
  const tanV = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) / MARGIN;
  const tanH = tanV * camera.aspect;
  // A corner (x, y, z) is in view of a camera at (cx, cy, Z) iff |x - cx| <= (Z - z) tanH and
  // |y - cy| <= (Z - z) tanV: reach[] holds the largest x + z tanH, -x + z tanH, y + z tanV,
  // -y + z tanV, depth the range of z.
  const reach = [-Infinity, -Infinity, -Infinity, -Infinity];
  const depth = [Infinity, -Infinity];
  const p = new THREE.Vector3();
  const toEye = new THREE.Matrix4();
  for (let j = 0; j <= FIT_FRAMES; j++) {
    place(Math.round((j * (count - 1)) / Math.max(FIT_FRAMES, 1)));
    for (const root of [robot, object, ghost]) root.updateMatrixWorld();
    for (const o of pieces) {
      toEye.multiplyMatrices(eye.matrixWorldInverse, o.matrixWorld);
      const { min, max } = o.geometry.boundingBox;
      for (let c = 0; c < 8; c++) {
        p.set(c & 1 ? max.x : min.x, c & 2 ? max.y : min.y, c & 4 ? max.z : min.z).applyMatrix4(toEye);
        reach[0] = Math.max(reach[0], p.x + p.z * tanH);
        reach[1] = Math.max(reach[1], -p.x + p.z * tanH);
        reach[2] = Math.max(reach[2], p.y + p.z * tanV);
        reach[3] = Math.max(reach[3], -p.y + p.z * tanV);
        depth[0] = Math.min(depth[0], p.z);
        depth[1] = Math.max(depth[1], p.z);
      }
    }
  }
  const z = Math.max((reach[0] + reach[1]) / (2 * tanH), (reach[2] + reach[3]) / (2 * tanV));
  const [cx, cy] = [(reach[0] - reach[1]) / 2, (reach[2] - reach[3]) / 2];
  // Orbit about the axis point halfway through the scene's depth.
  const distance = Math.max(z - (depth[0] + depth[1]) / 2, 1e-3);
  camera.position.set(cx, cy, z).applyMatrix4(eye.matrixWorld);
  controls.target.set(cx, cy, z - distance).applyMatrix4(eye.matrixWorld);
  camera.near = distance / 100;
  camera.far = 100 * (distance + depth[1] - depth[0]);
  camera.updateProjectionMatrix();
  controls.update();
  showFrame(current);
}
$('reset').addEventListener('click', resetView);

// Plots: attitude error (log axis), E, f_i against t, with the replay's cursor and the fault.
const plots = [
  { key: 'error', canvas: $('plot-error'), title: data.titles.error, log: true, series: F.attitude_error ? [[F.attitude_error, 0xd62728]] : [] },
  { key: 'energy', canvas: $('plot-energy'), title: data.titles.energy, series: [[F.energy, 0x1d2733]] },
  { key: 'force', canvas: $('plot-force'), title: data.titles.force, series: data.fingertips.map((_, i) => [F.force.map((f) => f[i]), fingerColor(i)]) },
];
// The plot of any recorded group, the reader's pick (a controller's own columns among them),
// at its own times; each series in a colour of its own, named in the plot's title on hover.
const SERIES_COLORS = [0x1f77b4, 0xd62728, 0x2ca02c, 0x9467bd, 0xff7f0e, 0x8c564b, 0xe377c2, 0x17becf, 0xbcbd22, 0x7f7f7f];
const chosen = { key: 'chosen', canvas: $('plot-chosen'), title: '', t: data.choices.t, series: [] };
plots.push(chosen);
for (const [i, group] of data.choices.groups.entries()) {
  const option = document.createElement('option');
  option.value = String(i);
  option.textContent = group.title;
  option.dataset.key = group.key;
  $('plot-choice').append(option);
}
function pick(i) {
  const group = data.choices.groups[i];
  if (!group) return;
  chosen.title = group.title;
  chosen.series = group.series.map((s, k) => [s, SERIES_COLORS[k % SERIES_COLORS.length]]);
  chosen.canvas.title = group.labels.join(', ');
}
// The first group until the reader picks another (the URL's #plot=KEY picks one too).
const wanted = new URLSearchParams(location.hash.slice(1)).get('plot');
const initial = Math.max(0, data.choices.groups.findIndex((g) => g.key === wanted));
$('plot-choice').value = String(initial);
pick(initial);
$('plot-choice').addEventListener('change', (e) => {
  pick(Number(e.target.value));
  drawPlot(chosen);
  drawCursors();
});
const css = (c) => `#${c.toString(16).padStart(6, '0')}`;
// The legend of the fingers' colours (f_i's lines, the fingertips' rims and contact dots).
for (const [i, tip] of data.fingertips.entries()) {
  const entry = document.createElement('span');
  const swatch = document.createElement('i');
  swatch.style.background = css(fingerColor(i));
  entry.title = tip.link;
  entry.append(swatch, `finger ${i + 1}`);
  $('legend').append(entry);
}
const PAD = { left: 44, right: 10, top: 18, bottom: 18 };
// Ticks [value, label] at 1, 2 or 5 × 10^k, about `space` px apart over [lo, hi] drawn `px` px long.
function linearTicks(lo, hi, px, space, unit = '') {
  const raw = Math.max(hi - lo, 1e-12) / Math.max(1, px / space);
  const p = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw * (1 - 1e-9));
  const decimals = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  const ticks = [];
  for (let k = Math.ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; k++) {
    ticks.push([k * step, `${(k * step).toFixed(decimals)}${unit}`]);
  }
  return ticks;
}
// Log ticks at the decades of [lo, hi] (log10 values), every n-th one if they would crowd, and
// at 2 and 5 times them too over a single decade.
function logTicks(lo, hi, px) {
  const every = Math.ceil((hi - lo) / Math.max(1, px / 14));
  const mantissas = hi - lo === 1 ? [1, 2, 5] : [1];
  const ticks = [];
  for (let k = Math.ceil(lo / every) * every; k <= hi; k += every) {
    for (const m of mantissas) if (k + Math.log10(m) <= hi) ticks.push([k + Math.log10(m), `${m}e${k}`]);
  }
  return ticks;
}
function drawPlot(plot) {
  const { canvas: c } = plot;
  const ratio = window.devicePixelRatio || 1;
  c.width = Math.max(1, Math.round(c.clientWidth * ratio));
  c.height = Math.max(1, Math.round(c.clientHeight * ratio));
  const g = c.getContext('2d');
  g.setTransform(ratio, 0, 0, ratio, 0, 0);
  const w = c.clientWidth;
  const h = c.clientHeight;
  // Plotted values: log10 on a log axis; values that map to no finite number (on a log axis
  // those <= 0) are skipped.
  const scale = plot.log ? Math.log10 : (v) => v;
  const values = plot.series.flatMap(([s]) => s.map(scale)).filter(Number.isFinite);
  let lo = values.length ? Math.min(...values) : 0;
  let hi = values.length ? Math.max(...values) : 0;
  if (plot.log) {
    lo = Math.floor(lo);
    hi = Math.ceil(hi);
  } else {
    const margin = 0.04 * (hi - lo);
    lo -= margin;
    hi += margin;
  }
  if (!(hi > lo)) { lo -= 1; hi += 1; }
  const [x0, y0, x1, y1] = [PAD.left, PAD.top, w - PAD.right, h - PAD.bottom];
  const x = (t) => x0 + ((t - t0) / Math.max(tEnd - t0, 1e-12)) * (x1 - x0);
  const y = (v) => y1 - ((v - lo) / (hi - lo)) * (y1 - y0);
  plot.x = x;
  plot.fromX = (px) => t0 + ((px - x0) / (x1 - x0)) * (tEnd - t0);
  const yTicks = plot.log ? logTicks(lo, hi, y1 - y0) : linearTicks(lo, hi, y1 - y0, 18);
  const xTicks = linearTicks(t0, tEnd, x1 - x0, 60, ' s');
  plot.ticks = { y: yTicks.map(([, label]) => label), x: xTicks.map(([, label]) => label) };
  g.clearRect(0, 0, w, h);
  g.font = '11px system-ui, sans-serif';
  g.fillStyle = '#1d2733';
  g.fillText(plot.title, x0, 12);
  // Grid lines and tick labels: values left of the frame, times below it.
  g.strokeStyle = '#eceff2';
  g.beginPath();
  for (const [v] of yTicks) { g.moveTo(x0, y(v)); g.lineTo(x1, y(v)); }
  for (const [t] of xTicks) { g.moveTo(x(t), y0); g.lineTo(x(t), y1); }
  g.stroke();
  g.strokeStyle = '#d5dbe1';
  g.strokeRect(x0, y0, x1 - x0, y1 - y0);
  g.fillStyle = '#5b6773';
  g.textAlign = 'right';
  g.textBaseline = 'middle';
  for (const [v, label] of yTicks) g.fillText(label, x0 - 4, y(v));
  g.textAlign = 'center';
  g.textBaseline = 'top';
  for (const [t, label] of xTicks) {
    const half = g.measureText(label).width / 2;
    g.fillText(label, Math.max(x0 + half - 2, Math.min(x(t), w - half - 1)), y1 + 3);
  }
  [g.textAlign, g.textBaseline] = ['left', 'alphabetic'];
  // The series, broken where a value is skipped.
  for (const [s, color] of plot.series) {
    g.strokeStyle = css(color);
    g.lineWidth = 1.4;
    g.beginPath();
    let drawing = false;
    s.forEach((v, k) => {
      const u = scale(v);
      if (!Number.isFinite(u)) { drawing = false; return; }
      const tk = (plot.t || F.t)[k];
      if (drawing) g.lineTo(x(tk), y(u)); else g.moveTo(x(tk), y(u));
      drawing = true;
    });
    g.stroke();
  }
  if (!plot.series.length) g.fillText(plot.key === 'chosen' ? '(nothing recorded)' : '(no desired attitude)', x0 + 8, h / 2);
  plot.background = g.getImageData(0, 0, c.width, c.height);
}
function drawCursors() {
  for (const plot of plots) {
    if (!plot.background) continue;
    const g = plot.canvas.getContext('2d');
    g.putImageData(plot.background, 0, 0);
    const h = plot.canvas.clientHeight;
    if (fault) {
      g.strokeStyle = css(FAULT_COLOR);
      g.setLineDash([4, 3]);
      g.beginPath(); g.moveTo(plot.x(faultTime), PAD.top); g.lineTo(plot.x(faultTime), h - PAD.bottom); g.stroke();
      g.setLineDash([]);
    }
    g.strokeStyle = '#e07b00';
    g.lineWidth = 1.5;
    g.beginPath(); g.moveTo(plot.x(time), PAD.top); g.lineTo(plot.x(time), h - PAD.bottom); g.stroke();
  }
}
for (const plot of plots) {
  const seekAt = (e) => { pause(); seek(plot.fromX(e.offsetX)); };
  plot.canvas.addEventListener('pointerdown', (e) => { seekAt(e); plot.canvas.setPointerCapture(e.pointerId); });
  plot.canvas.addEventListener('pointermove', (e) => { if (e.buttons) seekAt(e); });
}

function resize() {
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  if (framed) resetView();
  plots.forEach(drawPlot);
  drawCursors();
}
window.addEventListener('resize', resize);

let last = null;
function tick(now) {
  if (playing && last !== null) {
    const next = time + ((now - last) / 1000) * speed;
    seek(next);
    if (next >= tEnd) pause();
  }
  last = now;
  renderer.render(scene, camera);
  requestAnimationFrame(tick);
}

// The object's corners on screen, CSS pixels of the page: x0, y0, x1, y1.
function objectScreenBox() {
  const rect = canvas.getBoundingClientRect();
  const box = [Infinity, Infinity, -Infinity, -Infinity];
  object.updateMatrixWorld();
  for (const c of corners) {
    const p = new THREE.Vector3(...c).applyMatrix4(object.matrixWorld).project(camera);
    const x = rect.left + ((p.x + 1) / 2) * rect.width;
    const y = rect.top + ((1 - p.y) / 2) * rect.height;
    box[0] = Math.min(box[0], x); box[1] = Math.min(box[1], y);
    box[2] = Math.max(box[2], x); box[3] = Math.max(box[3], y);
  }
  return box.map(Math.round);
}

const hash = new URLSearchParams(location.hash.slice(1));
resize();
seek(hash.has('t') ? Number(hash.get('t')) : t0);
renderer.render(scene, camera);
requestAnimationFrame(tick);
if (hash.has('test')) {
  // Two frames later the canvas holds the requested time.
  requestAnimationFrame(() => requestAnimationFrame(() => {
    const body = document.body.dataset;
    body.errors = String(window.replayErrors.length);
    body.errorText = window.replayErrors.join(' | ');
    body.faultMarker = marker.hidden ? '0' : '1';
    body.faultShown = contacts.some((c) => c.lost.visible) ? '1' : '0';
    body.frame = String(current);
    body.time = String(time);
    body.objectBox = objectScreenBox().join(',');
    // The viewport the boxes are in, the camera's world-to-clip matrix (column-major), each
    // plot's tick labels, the f_i plot's box.
    body.viewport = `${window.innerWidth},${window.innerHeight}`;
    body.camera = camera.projectionMatrix.clone().multiply(camera.matrixWorldInverse).elements.join(',');
    for (const plot of plots) {
      body[`${plot.key}Ticks`] = plot.ticks.y.join(';');
      body[`${plot.key}TimeTicks`] = plot.ticks.x.join(';');
    }
    // The chosen plot's quantity and the groups it offers.
    body.chosenTitle = chosen.title;
    body.choices = data.choices.groups.map((g) => g.key).join(';');
    const r = $('plot-force').getBoundingClientRect();
    body.forcePlotBox = [r.left, r.top, r.right, r.bottom].map(Math.round).join(',');
    body.status = window.replayErrors.length ? 'error' : 'ok';
  }));
} else {
  document.body.dataset.status = 'ok';
}
