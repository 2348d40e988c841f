// Colours shared by the 3D view, the plots' legends and the metrics table.

/** One colour per controller kind, so a comparison reads the same everywhere. */
const BY_CONTROLLER = {
  'pid-adrc': '#4fb3ff',
  smc: '#ff9f43',
  pid: '#3ecf8e',
  ladrc: '#c387ff',
};
const SPARE = ['#ff6b9a', '#f5e14a', '#7ee0e0', '#b0b0b0'];

export function vehicleColor(controller, index = 0) {
  return BY_CONTROLLER[controller] || SPARE[index % SPARE.length];
}

/** Per-axis colours of the plots (x/roll red, y/pitch green, z/yaw blue, as body axes). */
export const AXIS_COLOR = { x: '#ff6b6b', y: '#5ad27a', z: '#5aa9ff', roll: '#ff6b6b', pitch: '#5ad27a', yaw: '#5aa9ff' };
export const INPUT_COLOR = { u1: '#e6e6e6', u2: '#ff6b6b', u3: '#5ad27a', u4: '#5aa9ff' };
