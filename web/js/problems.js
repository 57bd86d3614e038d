// The problems list under an editor: one row per diagnostic with its severity, line:col and
// message, a click on it jumping there; shared by the main page and the converter.

export function showProblems(list, counter, diagnostics, jumpTo) {
  list.replaceChildren();
  counter.textContent = diagnostics.length;
  if (!diagnostics.length) {
    list.append(Object.assign(document.createElement('li'), { className: 'none', textContent: 'No problems.' }));
  }
  for (const d of diagnostics) {
    const li = document.createElement('li');
    li.className = d.severity === 'warning' ? 'warning' : 'error';
    li.append(
      Object.assign(document.createElement('span'), { className: 'sev', textContent: d.severity === 'warning' ? '⚠' : '✖' }),
      Object.assign(document.createElement('span'), { className: 'at', textContent: `${d.line}:${d.col}` }),
      Object.assign(document.createElement('span'), { className: 'text', textContent: d.message }),
    );
    li.dataset.line = d.line;
    li.addEventListener('click', () => jumpTo(d.line, d.col));
    list.append(li);
  }
}
