// Time to the first frame of each display mode, as performance marks the page and its tests
// read (web/tests/measure.mjs): `wrmr:start:MODE` when a mode starts showing a model (the
// page opened in it, or switched to it) and `wrmr:first-frame:MODE` when that mode first puts
// the model on screen, with a `wrmr:ttff:MODE` measure between them.

const waiting = new Set();

/** The mode `name` was switched to: its clock starts. */
export function modeStarted(name) {
  performance.mark(`wrmr:start:${name}`);
  waiting.add(name);
}

/** The mode `name` drew the model; the first frame after its start is marked. */
export function frameShown(name) {
  if (!waiting.delete(name)) return;
  performance.mark(`wrmr:first-frame:${name}`);
  performance.measure(`wrmr:ttff:${name}`, `wrmr:start:${name}`, `wrmr:first-frame:${name}`);
}
