// Names of the six axes as the page shows them: table headers, plot labels, menus.
import { ANGLE_AXES } from './units.js';

/** The axes in the page's order: position, then attitude. */
export const AXES = ['x', 'y', 'z', 'roll', 'pitch', 'yaw'];

/** One symbol per axis. */
export const SYM = { x: 'x', y: 'y', z: 'z', roll: 'φ', pitch: 'θ', yaw: 'ψ' };

/** 'φ roll' for an angle, the name alone for a position (and for anything else). */
export const axisName = (a) => (ANGLE_AXES.has(a) ? `${SYM[a]} ${a}` : a);
