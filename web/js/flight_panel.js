// Flight controls: scenario and controller comparison (reconfigures the live session), set
// point entry and presets. Yaw is entered in degrees and sent in radians.
import { DEG2RAD, RAD2DEG, parseNumber } from './units.js';
import { vehicleColor } from './colors.js';

// Set-point presets (positions in m, yaw in degrees). These are targets, not parameter ranges.
const PRESETS = [
  { name: 'Paper hover', x: 4, y: 3, z: 6, yaw: 45 },
  { name: 'Origin, 2 m', x: 0, y: 0, z: 2, yaw: 0 },
  { name: 'Step +x 2 m', dx: 2 },
  { name: 'Yaw +90°', dyaw: 90 },
  { name: 'Climb +2 m', dz: 2 },
];
const FALLBACK_CONTROLLERS = [
  { id: 'pid-adrc', name: 'PID/ADRC' }, { id: 'smc', name: 'SMC' }, { id: 'pid', name: 'PID' }, { id: 'ladrc', name: 'LADRC' },
];

export class FlightPanel {
  constructor(container, api, toast, onLoaded) {
    this.el = container;
    this.api = api;
    this.toast = toast;
    this.onLoaded = onLoaded;
    this.reference = null;
    this.build();
  }

  build() {
    const h = (tag, props = {}, ...kids) => { const e = document.createElement(tag); Object.assign(e, props); e.append(...kids); return e; };
    this.scenarioSel = h('select', { id: 'sel-scenario' });
    this.scenarioDesc = h('p', { className: 'hint', id: 'scenario-desc' });
    this.scenarioSel.setAttribute('aria-describedby', 'scenario-desc');
    this.scenarioSel.addEventListener('change', () => this.describe());
    this.ctrlBox = h('div', { className: 'chips', role: 'group' });
    this.ctrlBox.setAttribute('aria-label', 'Controllers to compare');
    const load = h('button', { type: 'button', className: 'primary', id: 'btn-load', textContent: 'Load scenario' });
    load.title = 'Restart the live session with this scenario and these controllers';
    load.addEventListener('click', () => this.load());

    const fields = {};
    const grid = h('div', { className: 'grid4' });
    for (const [k, unit] of [['x', 'm'], ['y', 'm'], ['z', 'm'], ['yaw', '°']]) {
      const input = h('input', { type: 'text', id: `sp-${k}`, inputMode: 'decimal', autocomplete: 'off', className: 'num' });
      fields[k] = input;
      input.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') this.sendSetpoint(); });
      grid.append(h('label', { htmlFor: `sp-${k}` }, `${k === 'yaw' ? 'ψ yaw' : k} (${unit})`, input));
    }
    this.fields = fields;
    const go = h('button', { type: 'button', className: 'primary', id: 'btn-setpoint', textContent: 'Fly to set point' });
    go.addEventListener('click', () => this.sendSetpoint());
    const presets = h('div', { className: 'chips' });
    presets.setAttribute('role', 'group');
    presets.setAttribute('aria-label', 'Set-point presets');
    for (const p of PRESETS) {
      const b = h('button', { type: 'button', textContent: p.name });
      b.addEventListener('click', () => this.preset(p));
      presets.append(b);
    }
    this.curRef = h('p', { className: 'hint', id: 'cur-ref' });

    const fs1 = h('fieldset', {}, h('legend', { textContent: 'Scenario & controllers' }),
      h('div', { className: 'row' }, h('label', { htmlFor: 'sel-scenario', textContent: 'scenario' }), this.scenarioSel),
      this.scenarioDesc, this.ctrlBox, h('div', { className: 'row' }, load));
    const fs2 = h('fieldset', {}, h('legend', { textContent: 'Set point' }), grid,
      h('div', { className: 'row' }, go), this.curRef, presets);
    const keys = h('p', { className: 'hint' });
    keys.innerHTML = 'Keys: <kbd>Space</kbd> pause/resume · <kbd>.</kbd> single step · <kbd>r</kbd> reset · '
      + 'arrow keys orbit the 3D view when it has focus; Tab reaches every control.';
    this.el.append(fs1, fs2, keys);
    this.setControllers(FALLBACK_CONTROLLERS, ['pid-adrc']);
  }

  setScenarios(list, current) {
    this.scenarios = list;
    this.scenarioSel.replaceChildren(...list.map((s) => {
      const o = document.createElement('option');
      o.value = s.id;
      o.textContent = s.name ? `${s.id} — ${s.name}` : s.id;
      return o;
    }));
    if (current) this.scenarioSel.value = current;
    this.describe();
  }

  describe() {
    const s = (this.scenarios || []).find((x) => x.id === this.scenarioSel.value);
    this.scenarioDesc.textContent = s?.description || '';
  }

  setControllers(list, active = this.activeControllers()) {
    this.controllers = list.length ? list : FALLBACK_CONTROLLERS;
    this.ctrlBox.replaceChildren(...this.controllers.map((c, i) => {
      const id = c.id || c.name;
      const label = document.createElement('label');
      const cb = document.createElement('input');
      cb.type = 'checkbox';
      cb.value = id;
      cb.checked = active.includes(id);
      cb.dataset.controller = id;
      const sw = document.createElement('span');
      sw.className = 'swatch';
      sw.style.background = vehicleColor(id, i);
      label.title = c.description || id;
      label.append(cb, sw, document.createTextNode(c.label || c.short_name || id));
      return label;
    }));
  }

  activeControllers() {
    return [...(this.ctrlBox?.querySelectorAll('input:checked') || [])].map((c) => c.value);
  }

  /** Mirrors the session (from a frame): scenario, controllers, reference. */
  sync(frame) {
    if (frame.scenario && document.activeElement !== this.scenarioSel && this.loadedScenario !== frame.scenario) {
      this.loadedScenario = frame.scenario;
      this.scenarioSel.value = frame.scenario;
      this.describe();
    }
    const ctrls = (frame.vehicles || []).map((v) => v.controller).join(',');
    if (ctrls !== this.loadedControllers) {
      this.loadedControllers = ctrls;
      for (const cb of this.ctrlBox.querySelectorAll('input')) cb.checked = ctrls.split(',').includes(cb.value);
    }
    const r = frame.reference;
    if (r) {
      const txt = `current: x ${r.x.toFixed(2)}  y ${r.y.toFixed(2)}  z ${r.z.toFixed(2)} m  ψ ${(r.yaw * RAD2DEG).toFixed(1)}°`;
      if (this.curRef.textContent !== txt) this.curRef.textContent = txt;
      // The boxes follow the session's set point (changed here, by another page or a script),
      // except while the user is typing in one of them.
      const shown = this.shownRef;
      const moved = !shown || ['x', 'y', 'z', 'yaw'].some((k) => Math.abs(shown[k] - r[k]) > 1e-9);
      const editing = Object.values(this.fields).some((el) => el === document.activeElement || el.classList.contains('bad'));
      if (moved && !editing) { this.fillFields(r); this.shownRef = r; }
      this.reference = r;
    }
  }

  fillFields(r) {
    for (const k of ['x', 'y', 'z']) this.fields[k].value = String(+r[k].toFixed(3));
    this.fields.yaw.value = String(+(r.yaw * RAD2DEG).toFixed(2));
  }

  async sendSetpoint(ref) {
    const body = {};
    let src = ref;
    if (!src) {
      // Typed values: blank leaves that coordinate as it is; anything else must be a number.
      src = {};
      const bad = [];
      for (const [k, el] of Object.entries(this.fields)) {
        if (el.value.trim() === '') { src[k] = null; continue; }
        const got = parseNumber(el.value);
        if (got.error) bad.push(`${k === 'yaw' ? 'ψ yaw' : k}: “${el.value.trim().slice(0, 24)}” is ${got.error}`);
        else src[k] = got.value;
        el.classList.toggle('bad', !!got.error);
      }
      if (bad.length) { this.toast(`Set point not sent: ${bad.join('; ')}`); return; }
    }
    for (const k of ['x', 'y', 'z']) if (Number.isFinite(src[k])) body[k] = src[k];
    if (Number.isFinite(src.yaw)) body.yaw = src.yaw * DEG2RAD;
    try {
      await this.api.setReference(body);
    } catch (e) {
      this.toast(`Set point rejected: ${e.message}`);
    }
  }

  preset(p) {
    const r = this.reference || { x: 0, y: 0, z: 0, yaw: 0 };
    const cur = { x: r.x, y: r.y, z: r.z, yaw: r.yaw * RAD2DEG };
    const next = {
      x: p.x ?? cur.x + (p.dx || 0), y: p.y ?? cur.y + (p.dy || 0), z: p.z ?? cur.z + (p.dz || 0),
      yaw: p.yaw ?? cur.yaw + (p.dyaw || 0),
    };
    this.fillFields({ ...next, yaw: next.yaw * DEG2RAD });
    this.sendSetpoint(next);
  }

  async load() {
    const controllers = this.activeControllers();
    if (!controllers.length) { this.toast('Pick at least one controller'); return; }
    try {
      await this.api.control({ action: 'load', scenario: this.scenarioSel.value, controllers });
      this.reference = null;
      this.onLoaded?.();
    } catch (e) {
      this.toast(`Load failed: ${e.message}`);
    }
  }
}
