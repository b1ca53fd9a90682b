// SPDX-License-Identifier: MIT
// quatd-web's page: receives quatd's orientation over the WebSocket (subprotocol quatd-web.v1,
// docs/web.md) and draws it once per animation frame. #orientation keeps what was drawn last:
// data-q="w,x,y,z" (the chosen frame) and data-count (updates drawn).
import * as THREE from './three.module.js';
import { FRAMES, toFrame, vectorToFrame, euler, matrix } from './frames.js';
import { RollingPlot } from './plot.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const token = params.get('token') || '';
const DEG = 180 / Math.PI;

const ui = {
  frame: $('frame'), format: $('format'), orientation: $('orientation'), readout: $('readout'),
  connection: $('connection'), state: $('state'), events: $('events'),
};
if (FRAMES[params.get('frame')]) ui.frame.value = params.get('frame');
if (['euler', 'quaternion', 'matrix'].includes(params.get('format'))) ui.format.value = params.get('format');

// ---- 3D scene: the chosen frame's coordinates are the scene's.
function label(text, colour) {
  const c = document.createElement('canvas');
  c.width = c.height = 64;
  const g = c.getContext('2d');
  g.font = 'bold 44px sans-serif';
  g.fillStyle = colour;
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText(text, 32, 34);
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  s.scale.set(0.35, 0.35, 0.35);
  return s;
}

function axes(length, names, colours, width) {
  const group = new THREE.Group();
  const dirs = [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)];
  dirs.forEach((d, i) => {
    const arrow = new THREE.ArrowHelper(d, new THREE.Vector3(), length, colours[i], 0.15 * width, 0.08 * width);
    group.add(arrow);
    const l = label(names[i], '#' + colours[i].toString(16).padStart(6, '0'));
    l.position.copy(d.clone().multiplyScalar(length + 0.2));
    group.add(l);
  });
  return group;
}

class Scene {
  constructor(canvas) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
    this.renderer.setClearColor(0x15181c);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.1, 100);
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.55));
    const sun = new THREE.DirectionalLight(0xffffff, 0.7);
    sun.position.set(3, -2, 5);
    this.scene.add(sun);
    this.grid = new THREE.GridHelper(6, 12, 0x556070, 0x2c333c);
    this.scene.add(this.grid);
    this.body = new THREE.Group();
    const box = new THREE.Mesh(new THREE.BoxGeometry(1.2, 0.8, 0.25),
      new THREE.MeshLambertMaterial({ color: 0x3d6fb6, transparent: true, opacity: 0.85 }));
    this.body.add(box);
    this.body.add(axes(1.0, ['x', 'y', 'z'], [0xff5050, 0x50ff70, 0x5090ff], 1.2));
    this.scene.add(this.body);
    this.earth = null;
    this.setFrame('ENU');
  }

  setFrame(frame) {
    const f = FRAMES[frame];
    if (this.earth) this.scene.remove(this.earth);
    this.earth = axes(2.2, f.axes, [0xaa6666, 0x66aa66, 0x6688aa], 1.6);
    this.scene.add(this.earth);
    // The grid lies in the horizontal plane, whose normal is the frame's up; the camera looks
    // from the same place on the earth whatever the frame (south-east and above, in ENU).
    const up = new THREE.Vector3(...f.up);
    this.grid.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), up);
    this.camera.up.copy(up);
    this.camera.position.set(...vectorToFrame([3.2, -4.2, 2.6], frame));
    this.camera.lookAt(0, 0, 0);
  }

  draw(q) {
    const canvas = this.renderer.domElement;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== w || canvas.height !== h) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / Math.max(h, 1);
      this.camera.updateProjectionMatrix();
    }
    if (q) this.body.quaternion.set(q[1], q[2], q[3], q[0]);
    this.renderer.render(this.scene, this.camera);
  }
}

let scene = null;
try {
  scene = new Scene($('scene'));
} catch (e) {
  // The numbers and the plot work without WebGL.
  $('webgl-error').hidden = false;
  $('webgl-error').textContent = 'no WebGL here: ' + e.message;
}
ui.frame.addEventListener('change', () => {
  if (scene) scene.setFrame(ui.frame.value);
  redraw = true;
  redrawPlot = true;
});
ui.format.addEventListener('change', () => { redraw = true; });
if (scene) scene.setFrame(ui.frame.value);

// ---- Readouts.
const fmt = (v, d = 4) => (v >= 0 ? ' ' : '') + v.toFixed(d);
function readout(q) {
  switch (ui.format.value) {
    case 'quaternion':
      return `w ${fmt(q[0])}\nx ${fmt(q[1])}\ny ${fmt(q[2])}\nz ${fmt(q[3])}`;
    case 'matrix': {
      const m = matrix(q);
      return [0, 3, 6].map((i) => m.slice(i, i + 3).map((v) => fmt(v)).join(' ')).join('\n');
    }
    default: {
      const [y, p, r] = euler(q).map((v) => v * DEG);
      return `yaw   ${fmt(y, 2)}°\npitch ${fmt(p, 2)}°\nroll  ${fmt(r, 2)}°`;
    }
  }
}

const STATE_FLAGS = ['attitude_valid', 'heading_valid'];
function showFlags(flags) {
  ui.state.replaceChildren(...STATE_FLAGS.map((name) => {
    const li = document.createElement('li');
    li.textContent = name;
    li.className = flags.includes(name) ? 'on' : 'off';
    return li;
  }));
  ui.events.replaceChildren(...flags.filter((f) => !STATE_FLAGS.includes(f)).map((name) => {
    const li = document.createElement('li');
    li.textContent = name;
    li.className = 'event';
    return li;
  }));
}

function showStatus(m) {
  if (!m.connected) {
    ui.connection.textContent = 'quatd: ' + m.problem;
    ui.connection.className = 'bad';
    return;
  }
  const s = m.status || {};
  ui.connection.textContent = 'quatd ' + (s.release || '') + ': ' + (s.state || '?');
  ui.connection.className = s.state === 'streaming' ? 'good' : 'bad';
  $('st-source').textContent = s.source ? s.source.uri : '–';
  $('st-rate').textContent = typeof s.rate_hz === 'number' ? s.rate_hz.toFixed(1) + ' Hz' : '–';
  $('st-bias').textContent = Array.isArray(s.gyro_bias)
    ? s.gyro_bias.map((v) => (v * DEG).toFixed(3)).join(', ') + ' °/s' : '–';
  const cal = s.calibration;
  $('st-cal').textContent = !cal ? '–' : cal.identity ? 'none (identity)' : (cal.file || 'configured keys');
  $('st-samples').textContent = s.samples ?? '–';
  $('st-dropped').textContent = s.dropped_all_clients ?? '–';
  $('st-uptime').textContent = typeof s.uptime_s === 'number' ? s.uptime_s.toFixed(0) + ' s' : '–';
}

// ---- The stream.
let latest = null;   // the newest orientation message not drawn yet
let current = null;  // the one drawn last
let redraw = true;
let redrawPlot = false;
let count = 0;
let received = 0;
const plot = new RollingPlot($('plot'), (q) => euler(toFrame(q, ui.frame.value)).map((v) => v * DEG), 20);
let socket = null;

function connect() {
  const ws = new WebSocket(`ws://${location.host}/`, ['quatd-web.v1']);
  socket = ws;
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === 'orientation') {
      latest = m;
      ui.orientation.dataset.received = String(++received);
    } else if (m.type === 'status') {
      showStatus(m);
    } else if (m.type === 'history') {
      // The last seconds before this page connected, so that the plot starts full.
      for (const [t, ...q] of m.points) plot.add(t, q);
      drawnPoints = -1;
    } else if (m.type === 'hello') {
      $('controls').hidden = !m.control;
    } else if (m.type === 'control') {
      $('control-result').textContent = m.cmd + ': ' + (m.ok ? 'done' : m.message);
    }
  };
  ws.onclose = () => {
    ui.connection.textContent = 'quatd-web: disconnected, retrying…';
    ui.connection.className = 'bad';
    setTimeout(connect, 1000);
  };
}
connect();

for (const cmd of ['tare', 'reset']) {
  $(cmd).addEventListener('click', () => {
    if (socket && socket.readyState === WebSocket.OPEN)
      socket.send(JSON.stringify({ type: 'control', cmd, token }));
  });
}

let drawnPoints = -1;
let rateWindowStart = performance.now();
let rateWindowCount = 0;
// How many frames the page ran and the main-thread time they took, for the frame-rate bench
// (the budget at 60 frames/s is 16.7 ms): rendering is paced by requestAnimationFrame, so a
// page whose frames stay far inside the budget is smooth wherever the browser draws at 60.
let frames = 0;
let frameWorkMs = 0;
function frame(now) {
  const start = performance.now();
  if (latest) {
    current = latest;
    latest = null;
    ++count;
    ++rateWindowCount;
    redraw = true;
    plot.add(current.t, current.q);
    showFlags(current.flags || []);
  }
  if (now - rateWindowStart >= 1000) {
    $('st-page-rate').textContent = (rateWindowCount * 1000 / (now - rateWindowStart)).toFixed(1) + ' Hz';
    rateWindowStart = now;
    rateWindowCount = 0;
  }
  if (redraw && current) {
    const q = toFrame(current.q, ui.frame.value);
    ui.readout.textContent = readout(q);
    ui.orientation.dataset.q = q.map((v) => v.toFixed(6)).join(',');
    ui.orientation.dataset.count = String(count);
    if (scene) scene.draw(q);
    redraw = false;
  } else if (scene && !current) {
    scene.draw(null);
  }
  // The plot scrolls with new points only: at ≥ 30 updates a second that is smooth, and a
  // page with nothing new costs nothing.
  if (drawnPoints !== count || redrawPlot) {
    plot.draw();
    drawnPoints = count;
    redrawPlot = false;
  }
  ++frames;
  frameWorkMs += performance.now() - start;
  if (frames % 30 === 0) {
    ui.orientation.dataset.frames = String(frames);
    ui.orientation.dataset.frameWorkMs = frameWorkMs.toFixed(1);
  }
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);
