//! Mutations of HyperFun programs for robustness and differential tests: seeds (every example
//! and corpus model, plus one that covers every construct), pieces to insert, and edits.

use std::path::PathBuf;
use std::sync::OnceLock;

use proptest::prelude::*;

/// Every example and corpus model, plus a few that cover constructs the files may not.
pub fn seeds() -> &'static [String] {
    static SEEDS: OnceLock<Vec<String>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut seeds: Vec<String> = ["examples", "../shared/hyperfun/corpus"]
            .iter()
            .filter_map(|d| std::fs::read_dir(root.join(d)).ok())
            .flatten()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "hf"))
            .map(|p| std::fs::read_to_string(p).unwrap())
            .collect();
        seeds.push(
            "helper(x[3], a[1], s[3]) { s = [1, 0, 0]; helper = 1; }
             my_model(x[3], a[2], s[3]) {
               array c[3], t[3];
               c = [0, 0, 0]; t[1] = x[1]; t[2] = x[2]; t[3] = x[3];
               i = 1; acc = 0;
               while i < 4 and not (acc > 100) loop
                 if (t[i] + 1) * 2 > 0 or t[i] = 0 then acc = acc + t[i]^2; else acc = acc - 1; endif;
                 i = i + 1;
               endloop;
               d = hfRotate3DZ(t, a[1]);
               h = helper(t, a, s);
               my_model = hfSphere(t, c, 5) | -acc & h \\ 2 @ ~1 + sqrt(abs(acc)) / (1 + acc^2);
             }"
            .to_string(),
        );
        seeds
    })
}

/// Pieces of HyperFun to insert: every token kind, names of each kind, nasty numbers.
pub const PIECES: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ";",
    "=",
    "/=",
    "<",
    ">",
    "<=",
    ">=",
    "^",
    "+",
    "-",
    "~",
    "*",
    "/",
    "&",
    "|",
    "\\",
    "@",
    "--",
    "\"",
    "\"f\"",
    "array",
    "if",
    "then",
    "else",
    "endif",
    "while",
    "loop",
    "endloop",
    "and",
    "or",
    "not",
    "xor",
    "x",
    "a",
    "s",
    "x[1]",
    "s[2]",
    "a[9]",
    "my_model",
    "hfSphere",
    "hfBlock",
    "sqrt",
    "min",
    "hfA_Union",
    "t",
    "c",
    "0",
    "1e308",
    "1e-05",
    "05",
    ".",
    "1.",
    "-1e309",
    "0.0000001",
    "999999999",
    "\r",
    "\t",
    "\n",
    "é",
    "_",
    "#",
    "while 1 loop endloop;",
    "array big[1048576];",
    "((((((((((",
    "))))))))))",
    "m(x[3], a[1]) { m = 1; }",
    "x[0]",
    "x[4]",
    "1/0",
    "(-1)^0.5",
    "sqrt(-1)",
    "log(0)",
];

#[derive(Clone, Debug)]
pub enum Mutation {
    Delete {
        at: f64,
        len: usize,
    },
    Insert {
        at: f64,
        piece: usize,
    },
    Replace {
        at: f64,
        ch: char,
    },
    Duplicate {
        at: f64,
        len: usize,
    },
    Truncate {
        at: f64,
    },
    /// Replaces the next operator after `at` with another, keeping the syntax valid.
    Operator {
        at: f64,
        op: usize,
    },
    /// Replaces the next number after `at` with another.
    Number {
        at: f64,
        value: usize,
    },
}

const OPERATORS: &[char] = &['+', '-', '*', '/', '^', '|', '&', '\\', '@'];
const NUMBERS: &[&str] = &["0", "1", "2", "0.5", "0.0000001", "3.7", "100", "1e-9", "25"];

pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64, 1..40usize).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (0.0..1.0f64, 0..PIECES.len()).prop_map(|(at, piece)| Mutation::Insert { at, piece }),
        (0.0..1.0f64, any::<char>()).prop_map(|(at, ch)| Mutation::Replace { at, ch }),
        (0.0..1.0f64, 1..200usize).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
        (0.0..1.0f64).prop_map(|at| Mutation::Truncate { at }),
        (0.0..1.0f64, 0..OPERATORS.len()).prop_map(|(at, op)| Mutation::Operator { at, op }),
        (0.0..1.0f64, 0..NUMBERS.len()).prop_map(|(at, value)| Mutation::Number { at, value }),
    ]
}

/// The char boundary nearest below a fraction of the text.
fn position(text: &str, at: f64) -> usize {
    let mut i = ((text.len() as f64) * at) as usize;
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn end_after(text: &str, start: usize, len: usize) -> usize {
    text[start..].char_indices().nth(len).map_or(text.len(), |(i, _)| start + i)
}

pub fn apply(text: &mut String, m: &Mutation) {
    match *m {
        Mutation::Delete { at, len } => {
            let start = position(text, at);
            let end = end_after(text, start, len);
            text.replace_range(start..end, "");
        }
        Mutation::Insert { at, piece } => {
            let i = position(text, at);
            text.insert_str(i, &format!(" {} ", PIECES[piece]));
        }
        Mutation::Replace { at, ch } => {
            let start = position(text, at);
            let end = end_after(text, start, 1);
            text.replace_range(start..end, &ch.to_string());
        }
        Mutation::Duplicate { at, len } => {
            let start = position(text, at);
            let end = end_after(text, start, len);
            let copy = text[start..end].to_string();
            text.insert_str(end, &copy);
        }
        Mutation::Truncate { at } => {
            let i = position(text, at);
            text.truncate(i);
        }
        Mutation::Operator { at, op } => {
            let start = position(text, at);
            // Skip `--` comments' dashes: only a lone operator character is replaced.
            let found = text[start..].char_indices().find(|&(i, c)| {
                OPERATORS.contains(&c) && !text[start + i..].starts_with("--") && !text[..start + i].ends_with('-')
            });
            if let Some((i, c)) = found {
                let at = start + i;
                text.replace_range(at..at + c.len_utf8(), &OPERATORS[op].to_string());
            }
        }
        Mutation::Number { at, value } => {
            let start = position(text, at);
            if let Some(i) = text[start..].find(|c: char| c.is_ascii_digit()) {
                let begin = start + i;
                let len = text[begin..].find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(text.len() - begin);
                text.replace_range(begin..begin + len, NUMBERS[value]);
            }
        }
    }
}
