// The HyperFun language for CodeMirror: a StreamLanguage tokenizer (keywords, `--` comments and
// their `@param` lines, numbers, the library's callable names, the parameter arrays x a s) and
// completion of keywords and library names. HyperFun ignores case, so matching does too.
import { StreamLanguage, HighlightStyle, syntaxHighlighting, tags } from '../vendor/codemirror.js';
// Every callable name of the library with the kinds of its arguments.
import { LIBRARY_SIGNATURES as SIGNATURES } from './facts.js';

const KEYWORDS = ['array', 'if', 'then', 'else', 'endif', 'while', 'loop', 'endloop', 'and', 'or', 'not', 'xor'];


const keywords = new Set(KEYWORDS);
const functionNames = new Map(SIGNATURES.map((s) => [s.slice(0, s.indexOf('(')).toLowerCase(), s]));
const special = new Set(['x', 'a', 's']);

function token(stream, state) {
  if (stream.sol()) state.lineStart = true;
  if (stream.eatSpace()) return null;
  const atLineStart = state.lineStart;
  state.lineStart = false;
  if (stream.match('--')) {
    const isParam = /^\s*@param\b/.test(stream.string.slice(stream.pos));
    stream.skipToEnd();
    return isParam ? 'meta' : 'comment';
  }
  if (stream.match(/^(\d+\.?\d*|\.\d+)(e[-+]?\d+)?/i)) return 'number';
  if (stream.match(/^"[^"]*"?/)) return 'string';
  const word = stream.match(/^[a-z_][a-z0-9_]*/i);
  if (word) {
    const name = word[0].toLowerCase();
    if (keywords.has(name)) return 'keyword';
    if (functionNames.has(name)) return name.startsWith('hf') ? 'variableName.function.standard' : 'variableName.standard';
    if (special.has(name)) return 'variableName.special';
    if (atLineStart && stream.match(/^\s*\(/, false)) return 'variableName.definition';
    return 'variableName';
  }
  if (stream.match(/^[[\](){}]/)) return 'bracket';
  if (stream.match(/^(<=|>=|<>|[-+*/^=<>|&\\~@!,;:])/)) return 'operator';
  stream.next();
  return null;
}

export const hyperfunLanguage = StreamLanguage.define({
  name: 'hyperfun',
  startState: () => ({ lineStart: true }),
  copyState: (state) => ({ ...state }),
  token,
  languageData: { commentTokens: { line: '--' }, closeBrackets: { brackets: ['(', '[', '{'] } },
});

export const hyperfunHighlight = syntaxHighlighting(HighlightStyle.define([
  { tag: tags.keyword, color: 'var(--hl-keyword)', fontWeight: '600' },
  { tag: tags.comment, color: 'var(--hl-comment)', fontStyle: 'italic' },
  { tag: tags.meta, color: 'var(--hl-meta)', fontStyle: 'italic' },
  { tag: tags.number, color: 'var(--hl-number)' },
  { tag: tags.string, color: 'var(--hl-number)' },
  { tag: tags.standard(tags.function(tags.variableName)), color: 'var(--hl-function)' },
  { tag: tags.standard(tags.variableName), color: 'var(--hl-builtin)' },
  { tag: tags.special(tags.variableName), color: 'var(--hl-special)', fontWeight: '600' },
  { tag: tags.definition(tags.variableName), color: 'var(--hl-definition)', fontWeight: '600' },
  { tag: [tags.operator, tags.bracket], color: 'var(--hl-operator)' },
]));

const completions = [
  ...KEYWORDS.map((label) => ({ label, type: 'keyword' })),
  ...SIGNATURES.map((s) => ({ label: s.slice(0, s.indexOf('(')), detail: s.slice(s.indexOf('(')), type: 'function' })),
];

/** Completes keywords and library names from the word before the cursor (two letters at least). */
export function hyperfunCompletion(context) {
  const word = context.matchBefore(/[a-z_][a-z0-9_]*/i);
  if (!word || (word.to - word.from < 2 && !context.explicit)) return null;
  const line = context.state.doc.lineAt(context.pos);
  if (line.text.slice(0, context.pos - line.from).includes('--')) return null;
  return { from: word.from, options: completions, validFor: /^[a-z0-9_]*$/i };
}
