// Adaptive delivery on the page: the client probe and the server's engine (adaptive.js,
// /api/session) choose the display mode, each decision switches the viewer to it (the camera
// stays), and the page says which mode is on and why, in the server's words. The delivery
// menu pins a mode or goes back to Automatic; the choice goes to the server as an override,
// so its hysteresis knows, and is kept for the next visit. Pressing one of the viewer's mode
// buttons pins that mode too.
import { connectAdaptive } from './adaptive.js';

const STORED = 'wrmr.override';

export function createDelivery({ modes, available, menu, reason, interval }) {
  const labels = new Map(available.map((m) => [m.name, m.label]));
  let pinned = labels.has(localStorage.getItem(STORED)) ? localStorage.getItem(STORED) : null;
  let applying = false; // a decision is switching the mode, not the user
  let modelKey = null;
  let decisions = 0;

  menu.replaceChildren(
    new Option('Automatic', ''),
    ...available.map((m) => new Option(m.label, m.name)),
  );
  menu.value = pinned ?? '';

  function say(text, state) {
    reason.textContent = text;
    reason.dataset.state = state;
  }

  function apply(mode) {
    if (!labels.has(mode) || !modes.allowed(mode) || modes.current?.name === mode) return;
    applying = true;
    try {
      modes.setMode(mode);
    } finally {
      applying = false;
    }
  }

  function pin(mode) {
    pinned = mode;
    menu.value = mode ?? '';
    if (mode) localStorage.setItem(STORED, mode);
    else localStorage.removeItem(STORED);
    session.override(mode);
    say(mode ? `${labels.get(mode)}: your choice; asking the server…` : 'Automatic: asking the server…', 'waiting');
  }

  const session = connectAdaptive({
    interval,
    onDecision({ mode, reason: why, estimates }) {
      // A decision sent before the server saw the override would undo the user's choice;
      // while a mode is pinned, only one that says the pinned mode cannot run may leave it.
      if (pinned && mode !== pinned && estimates?.[pinned] != null) return;
      decisions += 1;
      document.body.dataset.decisions = decisions;
      document.body.dataset.delivery = mode;
      apply(mode);
      const shown = labels.get(mode) ?? mode;
      say(labels.has(mode) ? `${shown}: ${why}` : `${shown} is not available in this browser. ${why}`, pinned ? 'pinned' : 'automatic');
    },
    onError(error) {
      if (error.diagnostics?.length) return; // the editor shows a broken model's problems
      say(`The automatic choice is unavailable (${error.error}); the current mode stays.`, 'error');
    },
  });
  if (pinned) {
    apply(pinned);
    session.override(pinned);
  }
  say('Measuring this browser and its link to the server…', 'waiting');

  menu.addEventListener('change', () => {
    pin(menu.value || null);
    if (menu.value) apply(menu.value);
  });
  modes.addEventListener('change', ({ detail }) => {
    // A switch forced by the model's protection (a viewer's) is not the user's choice.
    if (!applying && !detail.forced && detail.mode !== pinned) pin(detail.mode);
  });

  // When a viewed model's protection lets more modes in again, the pinned one comes back.
  modes.addEventListener('allow', () => { if (pinned) apply(pinned); });

  return {
    /** The model on show changed: `{ source, object? }`, or a viewer's `{ model, version?,
     * object? }`; the engine weighs its cost (and for a viewer offers only the modes the
     * model's protection allows). */
    setModel(model) {
      const named = Object.fromEntries(Object.entries(model).filter(([, v]) => v != null));
      const key = JSON.stringify(named);
      if (key === modelKey) return;
      modelKey = key;
      session.setModel(named);
    },
    /** The slides the viewer would show in server-images mode, for the server to render ahead. */
    setSlides: (request) => session.setSlides(request),
    /** Measures the browser and its link again now (the periodic probe's work). */
    measureNow: () => session.measureNow(),
    get pinned() { return pinned; },
  };
}
