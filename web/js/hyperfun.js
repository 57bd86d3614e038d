// The HyperFun language for CodeMirror: a StreamLanguage tokenizer (keywords, `--` comments and
// their `@param` lines, numbers, the library's callable names, the parameter arrays x a s) and
// completion of keywords and library names. HyperFun ignores case, so matching does too.
import { StreamLanguage, HighlightStyle, syntaxHighlighting, tags } from '../vendor/codemirror.js';

const KEYWORDS = ['array', 'if', 'then', 'else', 'endif', 'while', 'loop', 'endloop', 'and', 'or', 'not', 'xor'];

// Every callable name of the library with the kinds of its arguments (crates/hyperfun's
// library::functions(); crates/cli/tests/browser.rs checks that the two lists agree).
const SIGNATURES = [
  'sqrt(real)', 'exp(real)', 'log(real)', 'logd(real)', 'sin(real)', 'cos(real)', 'tan(real)',
  'asin(real)', 'acos(real)', 'atan(real)', 'abs(real)', 'sinh(real)', 'cosh(real)', 'tanh(real)',
  'sign(real)', 'mod(real, real)', 'max(real, real)', 'min(real, real)', 'atan2(real, real)',
  'ceil(real)', 'floor(real)', 'int(real)', 'frac(real)', 'hfSphere(array, array, real)',
  'hfEllipsoid(array, array, real, real, real)', 'hfTorusZ(array, array, real, real)',
  'hfTorusX(array, array, real, real)', 'hfTorusY(array, array, real, real)',
  'hfEllCylX(array, array, real, real)', 'hfEllCylY(array, array, real, real)',
  'hfEllCylZ(array, array, real, real)', 'hfCylinderX(array, array, real)',
  'hfCylinderY(array, array, real)', 'hfCylinderZ(array, array, real)',
  'hfBlock(array, array, real, real, real)',
  'hfBlobby(array, array, array, array, array, array, real)',
  'hfMetaBall(array, array, array, array, array, array, real)',
  'hfSoft(array, array, array, array, array, real)', 'hfNoiseG(array, real, real, real)',
  'hfSuperell(array, array, real, real, real, real, real)', 'hfConeX(array, array, real)',
  'hfConeY(array, array, real)', 'hfConeZ(array, array, real)',
  'hfEllConeX(array, array, real, real)', 'hfEllConeY(array, array, real, real)',
  'hfEllConeZ(array, array, real, real)', 'hfScale3D(array, real, real, real)',
  'hfShift3D(array, real, real, real)', 'hfRotate3DZ(array, real)', 'hfRotate3DY(array, real)',
  'hfRotate3DX(array, real)', 'hfTwistZ(array, real, real, real, real)',
  'hfTwistY(array, real, real, real, real)', 'hfTwistX(array, real, real, real, real)',
  'hfStretch3D(array, array, real, real, real)', 'hfTaperZ(array, real, real, real, real)',
  'hfTaperY(array, real, real, real, real)', 'hfTaperX(array, real, real, real, real)',
  'hfSpaceMapCubic(array, array, array, array)', 'hfSpaceMapExp(array, array, array, array)',
  'hfBlendUni(real, real, real, real, real)', 'hfBlendInt(real, real, real, real, real)',
  'hfConvPoint(array, array, array, real)', 'hfConvLine(array, array, array, array, real)',
  'hfConvArc(array, array, array, array, array, array, array, real)',
  'hfConvTriangle(array, array, array, real)', 'hfConvLineR(array, array, array, real)',
  'hfConvCurve(array, array, array, real)', 'hfConvMesh(array, array, array, array, real)',
  'hfBezierVolume(array, real, real, real, array, array)', 'hfDConeX(array, array, real)',
  'hfDConeY(array, array, real)', 'hfDConeZ(array, array, real)',
  'hfDCylinder(array, array, array, real)', 'hfDEllipsoid(array, array, real, real, real)',
  'hfDTorusX(array, array, real, real)', 'hfDTorusY(array, array, real, real)',
  'hfDTorusZ(array, array, real, real)', 'hfDUni(real, real, real, real)',
  'hfDInt(real, real, real, real)', 'hfDSub(real, real, real, real)',
  'hfDBlendUni(real, real, real)', 'hfDBlendInt(real, real, real)',
  'hfSawtooth(real, real, real, real)', 'hfA_Wave(real, real, real, real)',
  'hfA_Union(real, real, array, array, array, real)', 'hfA_SetColor(real, array, real, real, real)',
  'hfA_SetAttributes(real, array, array)', 'hfA_Lerp(array, array, array, real, real, real)',
  'hfA_Cerp(array, array, array, real, real, real)', 'hfA_Clamp(real, real, real)',
  'hfA_Floor(real)', 'hfA_Pulse(real, real, real)', 'hfA_Step(real, real)',
  'hfA_SmoothStep(real, real, real, real, real, real)', 'hfA_Modulo(real, real)',
  'hfA_LookUpTable(real, array, array, array)', 'hfA_SmoothLookUpTable(real, array, array, array)',
  'hfA_Spline(array, array, real, real, real)', 'hfA_RGBToHSV(array, array)',
  'hfA_HSVToRGB(array, array)', 'hfA_CheckerBoard(array, array, array, array, array, array)',
  'hfA_Crackles(array, array, real, array, array)', 'hfA_Circles(array, array, array, array)',
  'hfA_NoiseG(array, real, real)', 'hfA_NoiseP(array)', 'hfA_Turbulence(array, real)',
];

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
