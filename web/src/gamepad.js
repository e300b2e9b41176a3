// The remote condition's controller: the browser's Gamepad API, read every frame. The
// server's session message says which stick axis or button pair drives each DoF
// (`session.gamepad`, one entry per DoF); this page only reads the pad.

/** The first connected gamepad, if any. */
export function firstGamepad() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const p of pads) if (p && p.connected) return p;
  return null;
}

const button = (pad, i) => {
  const b = pad.buttons && pad.buttons[i];
  return b ? (typeof b === 'number' ? b : b.value) : 0;
};

/** One value in [-1, 1] per DoF, from `pad` through the server's `layout`. */
export function axesFor(pad, layout) {
  return layout.map(({ input }) => {
    const v = input.kind === 'axis'
      ? input.sign * (pad.axes[input.index] ?? 0)
      : button(pad, input.plus) - button(pad, input.minus);
    return Math.max(-1, Math.min(1, v));
  });
}
