// 3D view (three.js): X-frame quadrotors posed from the streamed state, ground grid, target
// marker with heading, trails, orbit camera with an optional follow mode.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { vehicleColor } from './colors.js';

// The world is z up (DESIGN.md §2), three.js is y up. This is the one place that converts:
// a point (x, y, z) maps to (x, z, -y), i.e. the rotation C of -90° about x; an attitude R
// maps to C R C⁻¹, so a body-frame model built with the same mapping is posed correctly.
const C = new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(1, 0, 0), -Math.PI / 2);
const C_INV = C.clone().invert();
const _euler = new THREE.Euler();
const _q = new THREE.Quaternion();

/**
 * z-up world → three.js y-up. `p`: {x, y, z} (m); `att` (optional): {roll, pitch, yaw} (rad,
 * ZYX: R = Rz(ψ) Ry(θ) Rx(φ), the model's convention). Writes into `out` ({position, quaternion}).
 */
export function zUpToYUp(p, att, out = { position: new THREE.Vector3(), quaternion: new THREE.Quaternion() }) {
  out.position.set(p.x, p.z, -p.y);
  if (att) {
    _euler.set(att.roll, att.pitch, att.yaw, 'ZYX');
    _q.setFromEuler(_euler);
    out.quaternion.copy(C).multiply(_q).multiply(C_INV);
  }
  return out;
}
/** Shorthand for a body- or world-frame vector (z up) as a three.js Vector3. */
const v3 = (x, y, z) => zUpToYUp({ x, y, z }).position.clone();

const ARM = 0.2;        // paper's arm length l (m); drawn to scale, the view zooms in
const DRAW_SCALE = 4; // drones are drawn larger than life so attitude reads from afar
const TRAIL_POINTS = 6000;

function lineBetween(a, b, color, width = 1) {
  const g = new THREE.BufferGeometry().setFromPoints([a, b]);
  return new THREE.Line(g, new THREE.LineBasicMaterial({ color, linewidth: width }));
}

/** X-frame quadrotor in body coordinates (x forward, y left, z up), through zUpToYUp. */
function makeQuad(color) {
  const group = new THREE.Group();
  const body = new THREE.Group();
  body.scale.setScalar(DRAW_SCALE);
  group.add(body);
  const frameMat = new THREE.MeshStandardMaterial({ color, metalness: 0.2, roughness: 0.55 });
  const darkMat = new THREE.MeshStandardMaterial({ color: 0x2a2f36, metalness: 0.1, roughness: 0.8 });
  const hub = new THREE.Mesh(new THREE.BoxGeometry(0.09, 0.035, 0.09), frameMat);
  body.add(hub);
  // X frame: arms at ±45° from the nose; front rotors warm, rear rotors grey (heading at a glance).
  const rotorAngles = [45, -45, 135, -135];
  for (const deg of rotorAngles) {
    const a = THREE.MathUtils.degToRad(deg);
    const tip = v3(ARM * Math.cos(a), ARM * Math.sin(a), 0);
    const arm = new THREE.Mesh(new THREE.CylinderGeometry(0.008, 0.008, ARM, 8), darkMat);
    arm.position.copy(tip).multiplyScalar(0.5);
    arm.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), tip.clone().normalize());
    body.add(arm);
    const front = Math.abs(deg) < 90;
    const rotor = new THREE.Mesh(
      new THREE.CylinderGeometry(0.07, 0.07, 0.006, 24),
      new THREE.MeshStandardMaterial({ color: front ? 0xff8a3d : 0x9aa3ad, transparent: true, opacity: 0.55, roughness: 0.4 }));
    rotor.position.copy(tip).add(v3(0, 0, 0.02));
    body.add(rotor);
    const motor = new THREE.Mesh(new THREE.CylinderGeometry(0.014, 0.014, 0.03, 10), darkMat);
    motor.position.copy(tip).add(v3(0, 0, 0.005));
    body.add(motor);
  }
  // Body axes: x red (nose, longest), y green, z blue.
  const o = new THREE.Vector3();
  body.add(lineBetween(o, v3(0.34, 0, 0), 0xff5050));
  body.add(lineBetween(o, v3(0, 0.16, 0), 0x50d070));
  body.add(lineBetween(o, v3(0, 0, 0.16), 0x5aa9ff));
  const nose = new THREE.Mesh(new THREE.ConeGeometry(0.02, 0.06, 12), new THREE.MeshBasicMaterial({ color: 0xff5050 }));
  nose.position.copy(v3(0.34, 0, 0));
  nose.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), v3(1, 0, 0));
  body.add(nose);
  return group;
}

function makeTrail(color) {
  const geom = new THREE.BufferGeometry();
  const pos = new Float32Array(TRAIL_POINTS * 3);
  geom.setAttribute('position', new THREE.BufferAttribute(pos, 3).setUsage(THREE.DynamicDrawUsage));
  geom.setDrawRange(0, 0);
  const line = new THREE.Line(geom, new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.7 }));
  line.frustumCulled = false;
  return { line, pos, n: 0, lastT: -Infinity };
}

function makeTarget() {
  const g = new THREE.Group();
  const ring = new THREE.Mesh(new THREE.TorusGeometry(0.35, 0.012, 8, 48),
    new THREE.MeshBasicMaterial({ color: 0xffd166 }));
  ring.rotation.x = Math.PI / 2;  // three's torus lies in its x-y plane; turn it parallel to the ground
  g.add(ring);
  const head = new THREE.Group();  // heading arrow, rotated by the reference yaw
  head.add(lineBetween(new THREE.Vector3(), v3(0.6, 0, 0), 0xffd166));
  const tip = new THREE.Mesh(new THREE.ConeGeometry(0.04, 0.12, 12), new THREE.MeshBasicMaterial({ color: 0xffd166 }));
  tip.position.copy(v3(0.6, 0, 0));
  tip.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), v3(1, 0, 0));
  head.add(tip);
  g.add(head);
  const pole = new THREE.Group();
  g.add(pole);
  return { group: g, head, pole };
}

export class Scene3D {
  constructor(container, legendEl, hudEl) {
    this.container = container;
    this.legendEl = legendEl;
    this.hudEl = hudEl;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(0x0d1014);
    container.prepend(this.renderer.domElement);
    this.renderer.domElement.setAttribute('aria-label', '3D view of the quadrotors');
    this.renderer.domElement.setAttribute('role', 'img');

    this.scene = new THREE.Scene();
    this.scene.fog = new THREE.Fog(0x0d1014, 30, 70);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.05, 200);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    // Arrow keys orbit only while the canvas has focus (on window they would hijack sliders).
    this.renderer.domElement.tabIndex = 0;
    this.controls.listenToKeyEvents?.(this.renderer.domElement);
    this.homeView();

    this.scene.add(new THREE.HemisphereLight(0xdde8ff, 0x202428, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.copy(v3(6, -4, 12));
    this.scene.add(sun);

    const grid = new THREE.GridHelper(20, 20, 0x3a4656, 0x232a33);  // 1 m cells, in the world x-y plane
    this.scene.add(grid);
    const fine = new THREE.GridHelper(20, 100, 0x1b2027, 0x1b2027);
    fine.position.y = -0.001;
    this.scene.add(fine);
    // World axes at the origin: x red, y green, z blue (1 m).
    const o = new THREE.Vector3();
    this.scene.add(lineBetween(o, v3(1, 0, 0), 0xff5050), lineBetween(o, v3(0, 1, 0), 0x50d070), lineBetween(o, v3(0, 0, 1), 0x5aa9ff));

    this.target = makeTarget();
    this.scene.add(this.target.group);
    this.targetPole = null;

    this.vehicles = [];  // {controller, mesh, trail, shadow}
    this.signature = '';
    this.follow = false;
    this.showTrail = true;
    this.frame = null;
    this.pose = { position: new THREE.Vector3(), quaternion: new THREE.Quaternion() };

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  /** Frames the start (origin) and the reference: looks at their midpoint from south-west. */
  homeView(ref = this.frame?.reference) {
    const r = ref || { x: 4, y: 3, z: 6 };
    const c = { x: r.x * 0.6, y: r.y * 0.6, z: r.z * 0.72 };
    const extent = Math.max(2.5, Math.hypot(r.x, r.y, r.z) / 2 + 1.2);
    const dir = v3(-0.5, -0.85, 0.32).normalize();
    const center = v3(c.x, c.y, c.z);
    this.controls.target.copy(center);
    this.camera.position.copy(center).addScaledVector(dir, extent * 1.6);
    this.controls.update();
  }

  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  setVehicles(list) {
    for (const v of this.vehicles) this.scene.remove(v.mesh, v.trail.line, v.shadow);
    this.vehicles = list.map((v, i) => {
      const color = vehicleColor(v.controller, i);
      const mesh = makeQuad(color);
      const trail = makeTrail(color);
      const shadow = new THREE.Mesh(new THREE.CircleGeometry(0.35, 24),
        new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.35, depthWrite: false }));
      shadow.rotation.x = -Math.PI / 2;
      this.scene.add(mesh, trail.line, shadow);
      return { controller: v.controller, color, mesh, trail, shadow, mark: '' };
    });
    this.legendEl.replaceChildren(...this.vehicles.map((v) => {
      const li = document.createElement('li');
      const sw = document.createElement('span');
      sw.className = 'sw';
      sw.style.background = v.color;
      v.label = document.createTextNode(v.controller);
      li.append(sw, v.label);
      return li;
    }));
  }

  /** Landed on the ground plane (plant.ground = 1) or failed: a ring of contact under the
   *  vehicle and a word in the legend. */
  markVehicle(v, veh) {
    const mark = veh.status && veh.status !== 'ok' ? veh.status : veh.landed ? 'landed' : '';
    if (mark === v.mark) return;
    v.mark = mark;
    v.label.textContent = mark ? `${v.controller} · ${mark}` : v.controller;
    v.label.parentNode.dataset.mark = mark;
    v.shadow.material.color.set(veh.landed ? 0xf0b429 : 0x000000);
    v.shadow.material.opacity = veh.landed ? 0.8 : 0.35;
  }

  clearTrails() {
    for (const v of this.vehicles) { v.trail.n = 0; v.trail.lastT = -Infinity; v.trail.line.geometry.setDrawRange(0, 0); }
  }

  /** Latest frame (pose) plus its samples (trail). */
  ingest(frame) {
    const list = frame.vehicles || [];
    const sig = list.map((v) => v.controller).join(',');
    if (sig !== this.signature) { this.signature = sig; this.setVehicles(list); }
    if (!this.frame && frame.reference) { this.frame = frame; this.homeView(frame.reference); }
    this.frame = frame;
    (frame.samples || []).forEach((s, i) => {
      const v = this.vehicles[i];
      if (!v || !s.t) return;
      const tr = v.trail;
      if (s.t.length && s.t[s.t.length - 1] < tr.lastT - 0.5) { tr.n = 0; tr.lastT = -Infinity; }
      for (let k = 0; k < s.t.length; k += 2) {  // every other sample is plenty for a line
        if (s.t[k] <= tr.lastT) continue;
        tr.lastT = s.t[k];
        if (tr.n >= TRAIL_POINTS) { tr.pos.copyWithin(0, 3 * (TRAIL_POINTS / 2)); tr.n = TRAIL_POINTS / 2; }
        const p = zUpToYUp({ x: s.x[k], y: s.y[k], z: s.z[k] }, null, this.pose).position;
        tr.pos[3 * tr.n] = p.x; tr.pos[3 * tr.n + 1] = p.y; tr.pos[3 * tr.n + 2] = p.z;
        tr.n++;
      }
      tr.line.geometry.attributes.position.needsUpdate = true;
      tr.line.geometry.setDrawRange(0, tr.n);
    });
  }

  render() {
    const f = this.frame;
    if (f) {
      f.vehicles?.forEach((veh, i) => {
        const v = this.vehicles[i];
        if (!v || !veh.state) return;
        zUpToYUp(veh.state, veh.state, this.pose);
        v.mesh.position.copy(this.pose.position);
        v.mesh.quaternion.copy(this.pose.quaternion);
        v.shadow.position.set(this.pose.position.x, 0.002, this.pose.position.z);
        this.markVehicle(v, veh);
        v.trail.line.visible = this.showTrail;
      });
      if (f.reference) {
        const r = f.reference;
        zUpToYUp(r, { roll: 0, pitch: 0, yaw: r.yaw || 0 }, this.pose);
        this.target.group.position.copy(this.pose.position);
        this.target.head.quaternion.copy(this.pose.quaternion);
        this.updatePole(r.z);
      }
      const lead = this.vehicles[0];
      if (this.follow && lead) {
        const d = lead.mesh.position.clone().sub(this.controls.target);
        this.controls.target.add(d);
        this.camera.position.add(d);
      }
      if (this.hudEl && f.vehicles?.[0]?.state) {
        const s = f.vehicles[0].state;
        this.hudEl.textContent = `x ${s.x.toFixed(2)}  y ${s.y.toFixed(2)}  z ${s.z.toFixed(2)} m\n` +
          `φ ${(s.roll * 57.29578).toFixed(1)}°  θ ${(s.pitch * 57.29578).toFixed(1)}°  ψ ${(s.yaw * 57.29578).toFixed(1)}°`;
      }
    }
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }

  /** Dashed vertical line from the ground to the target. */
  updatePole(z) {
    if (this.targetPole && this.targetPole.userData.z === z) return;
    if (this.targetPole) this.target.pole.remove(this.targetPole);
    const line = lineBetween(new THREE.Vector3(), v3(0, 0, -z), 0x806a33);
    line.userData.z = z;
    this.targetPole = line;
    this.target.pole.add(line);
  }

  /** Fraction of canvas pixels that differ from the clear colour (tests use it). */
  nonBlankFraction() {
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let n = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - 0x0d) + Math.abs(px[i + 1] - 0x10) + Math.abs(px[i + 2] - 0x14) > 24) n++;
    }
    return n / (w * h);
  }
}
