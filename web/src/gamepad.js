// The remote condition's controller: the browser's Gamepad API, read every frame, one
// axis per DoF (mode-2 sticks where the DoF's name says which), values in [-1, 1].

// DoF name → [axis index, sign]. Standard gamepad axes: 0 left x, 1 left y (down +),
// 2 right x, 3 right y (down +). bomi's frame is x forward, y left, z up.
const AXES = {
  forward: [3, -1], lateral: [2, -1], vertical: [1, -1], yaw_rate: [0, -1],
  roll: [2, 1], pitch: [3, -1], speed: [1, -1],
  x: [1, -1], y: [0, -1], z: [3, -1], roll_rate: [2, 1], pitch_rate: [3, 1],
};

/** The first connected gamepad, if any. */
export function firstGamepad() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const p of pads) if (p && p.connected) return p;
  return null;
}

/** The axes of `pad` for `dofs`, each in [-1, 1]. */
export function axesFor(pad, dofs) {
  return dofs.map((name, j) => {
    const [axis, sign] = AXES[name] || [j, 1];
    const v = pad.axes[axis] ?? 0;
    return Math.max(-1, Math.min(1, sign * v));
  });
}
