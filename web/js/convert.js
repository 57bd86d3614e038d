// The converter page: HyperFun on the left in the client's editor (highlighting, completion,
// the compiler's markers), the generated JavaScript module or GLSL shader on the right,
// converted again a moment after each edit (the request in flight aborted), with the
// problems list, and Copy and Download. The source is kept in this browser between visits;
// `convert.html#example=NAME.hf` starts from an example.
import * as api from './api.js';
import { createEditor } from './editor.js';
import { showProblems } from './problems.js';
import { download } from './files.js';

const $ = (id) => document.getElementById(id);
const PAUSE_MS = 300;
const SAVED = 'wrmr.converter.source';
const LANGUAGES = { js: { name: 'JavaScript', extension: 'mjs', type: 'text/javascript' }, glsl: { name: 'GLSL', extension: 'frag', type: 'text/plain' } };

let to = 'js';
let timer = 0;
let controller = null;
let output = { text: '', to, name: 'model' }; // the code on show and what it was made from
let name = 'model';

const editor = createEditor($('editor'), { onChange: () => { localStorage.setItem(SAVED, editor.getSource()); schedule(); }, onRun: () => run() });
const outputPane = $('cv-output');
const statusLine = $('cv-status');

function say(text, kind = '') {
  statusLine.textContent = text;
  statusLine.className = `st ${kind}`.trim();
}

function schedule() {
  clearTimeout(timer);
  timer = setTimeout(run, PAUSE_MS);
}

/** Compiles for the markers and converts, both at once; an older run in flight is aborted. */
async function run() {
  clearTimeout(timer);
  controller?.abort();
  controller = new AbortController();
  const { signal } = controller;
  const source = editor.getSource();
  const request = { source, to, compact: $('cv-compact').checked };
  document.body.dataset.busy = 'true';
  say(`Converting to ${LANGUAGES[to].name}…`, 'busy');
  const started = performance.now();
  const [report, code] = await Promise.allSettled([api.compile(source, signal), api.convert(request, signal)]);
  if (signal.aborted) return;
  if (report.status === 'fulfilled') {
    editor.setDiagnostics(report.value.diagnostics);
    showProblems($('problems'), $('problem-count'), report.value.diagnostics, editor.jumpTo);
  }
  if (code.status === 'fulfilled') {
    output = { text: code.value, to, name };
    outputPane.textContent = code.value;
    outputPane.classList.remove('stale');
    $('cv-what').textContent = LANGUAGES[to].name + (request.compact ? ', compact' : '');
    $('cv-size').textContent = `${code.value.split('\n').length.toLocaleString('en')} lines · ${(code.value.length / 1024).toFixed(1)} KB`;
    say(`Converted in ${(performance.now() - started).toFixed(0)} ms`, 'ok');
  } else {
    const error = code.reason;
    if (error.diagnostics?.length && report.status !== 'fulfilled') {
      editor.setDiagnostics(error.diagnostics);
      showProblems($('problems'), $('problem-count'), error.diagnostics, editor.jumpTo);
    }
    outputPane.classList.add('stale');
    say(error.diagnostics?.length ? 'The model does not compile: the code shown is the last that did.' : `Not converted: ${error.message}`, 'error');
  }
  document.body.dataset.busy = 'false';
  document.body.dataset.converted = String(code.status === 'fulfilled');
}

for (const button of document.querySelectorAll('[data-to]')) {
  button.addEventListener('click', () => {
    to = button.dataset.to;
    for (const b of document.querySelectorAll('[data-to]')) b.classList.toggle('on', b === button);
    run();
  });
}
$('cv-compact').addEventListener('change', run);

$('cv-copy').addEventListener('click', async () => {
  try {
    await navigator.clipboard.writeText(output.text);
    say('Copied to the clipboard', 'ok');
  } catch {
    // Without clipboard permission, select the code so that Ctrl+C copies it.
    getSelection().selectAllChildren(outputPane);
    say('Press Ctrl+C to copy the selected code');
  }
});
$('cv-download').addEventListener('click', () => {
  const language = LANGUAGES[output.to];
  download(new Blob([output.text], { type: language.type }), `${output.name}.${language.extension}`);
});

$('theme-toggle').addEventListener('click', () => {
  const theme = document.documentElement.dataset.theme === 'dark' ? 'light' : 'dark';
  document.documentElement.dataset.theme = theme;
  localStorage.setItem('wrmr.theme', theme);
});

async function start() {
  const examples = await api.listExamples().catch(() => []);
  const select = $('cv-example');
  select.append(...examples.map((e) => Object.assign(document.createElement('option'), { value: e.file, textContent: e.name, title: e.description })));
  const open = (example) => {
    name = example.name;
    editor.setSource(example.source);
    run();
  };
  select.addEventListener('change', () => {
    const example = examples.find((e) => e.file === select.value);
    if (example) open(example);
    select.value = '';
  });
  const linked = examples.find((e) => e.file === new URLSearchParams(location.hash.slice(1)).get('example'));
  const saved = localStorage.getItem(SAVED);
  if (linked) open(linked);
  else if (saved !== null) { editor.setSource(saved); run(); }
  else if (examples.length) open(examples.find((e) => e.file === 'csg_colours.hf') ?? examples[0]);
  else run();
}
start();
