// Modal questions in the page's own <dialog>: a name to type, or a yes/no.

const dialog = document.getElementById('dialog');
const title = document.getElementById('dialog-title');
const text = document.getElementById('dialog-text');
const input = document.getElementById('dialog-input');
const ok = document.getElementById('dialog-ok');

function ask({ heading, body, value, okLabel }) {
  title.textContent = heading;
  text.textContent = body ?? '';
  text.hidden = !body;
  input.hidden = value === undefined;
  input.value = value ?? '';
  ok.textContent = okLabel;
  dialog.returnValue = '';
  dialog.showModal();
  if (!input.hidden) input.select();
  return new Promise((resolve) => {
    dialog.addEventListener('close', () => resolve(dialog.returnValue === 'ok'), { once: true });
  });
}

/** Asks for a name; null when cancelled or left empty. */
export async function promptName(heading, value, okLabel = 'Save') {
  const confirmed = await ask({ heading, value, okLabel });
  const name = input.value.trim();
  return confirmed && name ? name : null;
}

/** Asks to go ahead with something; true for yes. */
export const confirmAction = (heading, body, okLabel) => ask({ heading, body, okLabel });
