// The code editor: CodeMirror 6 with the HyperFun language, line numbers, history, bracket
// matching, completion, and the compiler's diagnostics as lint markers at their line:col.
import {
  EditorState, EditorView, keymap, lineNumbers, highlightActiveLine, highlightActiveLineGutter,
  highlightSpecialChars, drawSelection, dropCursor, rectangularSelection, crosshairCursor,
  bracketMatching, indentOnInput, foldGutter, foldKeymap, indentUnit, defaultKeymap, history,
  historyKeymap, indentWithTab, searchKeymap, highlightSelectionMatches, closeBrackets,
  closeBracketsKeymap, autocompletion, completionKeymap, setDiagnostics, lintGutter, lintKeymap,
} from '../vendor/codemirror.js';
import { hyperfunLanguage, hyperfunHighlight, hyperfunCompletion } from './hyperfun.js';

const theme = EditorView.theme({
  '&': { color: 'var(--text)', backgroundColor: 'var(--panel)' },
  '.cm-content': { caretColor: 'var(--accent)' },
  '.cm-cursor, .cm-dropCursor': { borderLeftColor: 'var(--accent)' },
  '&.cm-focused .cm-selectionBackground, .cm-selectionBackground, .cm-content ::selection': { backgroundColor: 'var(--selection)' },
  '.cm-activeLine': { backgroundColor: 'var(--active-line)' },
  '.cm-gutters': { backgroundColor: 'var(--panel)', color: 'var(--muted)', border: 'none' },
  '.cm-activeLineGutter': { backgroundColor: 'var(--active-line)', color: 'var(--text)' },
  '&.cm-focused .cm-matchingBracket': { backgroundColor: 'var(--hover)', outline: '1px solid var(--accent)' },
  '.cm-tooltip': { backgroundColor: 'var(--panel)', border: '1px solid var(--border)', color: 'var(--text)' },
  '.cm-tooltip-autocomplete > ul > li[aria-selected]': { backgroundColor: 'var(--selection)', color: 'var(--text)' },
  '.cm-completionDetail': { color: 'var(--muted)' },
  '.cm-panels': { backgroundColor: 'var(--panel-2)', color: 'var(--text)' },
});

/** Converts a 1-based line and a column counted in characters to a document offset. */
function offsetOf(doc, line, col) {
  const l = doc.line(Math.min(Math.max(line, 1), doc.lines));
  let offset = 0;
  let chars = 1;
  for (const ch of l.text) {
    if (chars >= col) break;
    offset += ch.length;
    chars += 1;
  }
  return l.from + offset;
}

/** The range a diagnostic covers: its end when given, else the word (or character) at its start. */
function rangeOf(doc, d) {
  const from = offsetOf(doc, d.line, d.col);
  let to = d.end_line ? offsetOf(doc, d.end_line, d.end_col) : from;
  if (to <= from) {
    const rest = doc.sliceString(from, doc.lineAt(from).to);
    to = from + Math.max(/^\w*/.exec(rest)[0].length, rest.length ? 1 : 0);
  }
  return { from, to };
}

export function createEditor(parent, { onChange, onRun }) {
  const extensions = [
    lineNumbers(), lintGutter(), foldGutter(), highlightActiveLineGutter(), highlightSpecialChars(),
    history(), drawSelection(), dropCursor(), EditorState.allowMultipleSelections.of(true),
    indentOnInput(), indentUnit.of('  '), bracketMatching(), closeBrackets(),
    autocompletion({ override: [hyperfunCompletion] }), rectangularSelection(), crosshairCursor(),
    highlightActiveLine(), highlightSelectionMatches(), EditorView.lineWrapping, hyperfunLanguage, hyperfunHighlight, theme,
    keymap.of([
      { key: 'Mod-Enter', preventDefault: true, run: () => { onRun(); return true; } },
      ...closeBracketsKeymap, ...defaultKeymap, ...searchKeymap, ...historyKeymap, ...foldKeymap,
      ...completionKeymap, ...lintKeymap, indentWithTab,
    ]),
    EditorView.updateListener.of((update) => { if (update.docChanged) onChange(); }),
  ];
  const view = new EditorView({ parent, state: EditorState.create({ doc: '', extensions }) });

  return {
    view,
    getSource: () => view.state.doc.toString(),
    /** Replaces the whole text with a fresh history: opening another model is not an edit. */
    setSource(text) {
      view.setState(EditorState.create({ doc: text, extensions }));
    },
    /** Shows the compiler's diagnostics; each gets the range it names. */
    setDiagnostics(diagnostics) {
      const doc = view.state.doc;
      const marks = diagnostics.map((d) => ({ ...rangeOf(doc, d), severity: d.severity === 'warning' ? 'warning' : 'error', message: d.message }));
      view.dispatch(setDiagnostics(view.state, marks));
    },
    jumpTo(line, col) {
      const at = offsetOf(view.state.doc, line, col);
      view.dispatch({ selection: { anchor: at }, effects: EditorView.scrollIntoView(at, { y: 'center' }) });
      view.focus();
    },
  };
}
