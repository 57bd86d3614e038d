//! Robustness: random and mutated programs (mutations of every example and corpus file) never
//! make the lexer, parser, checker, renderer of diagnostics or interpreter panic, hang or
//! overflow. The budget is `WRMR_FUZZ_CASES` cases per property (default 1500 in CI).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};
use std::thread::ThreadId;
use std::time::{Duration, Instant};

use hyperfun::interp::{evaluate, Limits};
use hyperfun::{compile, SourceFile};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("WRMR_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1500)
}

/// Every example and corpus model, plus a few that cover constructs the files may not.
fn seeds() -> &'static [String] {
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
const PIECES: &[&str] = &[
    "(", ")", "[", "]", "{", "}", ",", ";", "=", "/=", "<", ">", "<=", ">=", "^", "+", "-", "~",
    "*", "/", "&", "|", "\\", "@", "--", "\"", "\"f\"", "array", "if", "then", "else", "endif",
    "while", "loop", "endloop", "and", "or", "not", "xor", "x", "a", "s", "x[1]", "s[2]", "a[9]",
    "my_model", "hfSphere", "hfBlock", "sqrt", "min", "hfA_Union", "t", "c", "0", "1e308",
    "1e-05", "05", ".", "1.", "-1e309", "0.0000001", "999999999", "\r", "\t", "\n", "é", "_",
    "#", "while 1 loop endloop;", "array big[1048576];", "((((((((((", "))))))))))",
    "m(x[3], a[1]) { m = 1; }", "x[0]", "x[4]", "1/0", "(-1)^0.5", "sqrt(-1)", "log(0)",
];

#[derive(Clone, Debug)]
enum Mutation {
    Delete { at: f64, len: usize },
    Insert { at: f64, piece: usize },
    Replace { at: f64, ch: char },
    Duplicate { at: f64, len: usize },
    Truncate { at: f64 },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64, 1..40usize).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (0.0..1.0f64, 0..PIECES.len()).prop_map(|(at, piece)| Mutation::Insert { at, piece }),
        (0.0..1.0f64, any::<char>()).prop_map(|(at, ch)| Mutation::Replace { at, ch }),
        (0.0..1.0f64, 1..200usize).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
        (0.0..1.0f64).prop_map(|at| Mutation::Truncate { at }),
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

fn apply(text: &mut String, m: &Mutation) {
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
    }
}

/// The input each test thread is working on, and since when.
type Running = Mutex<HashMap<ThreadId, (Instant, String)>>;

/// A hang would stall CI silently: a watchdog prints the input that hangs and aborts.
fn watch(text: &str) -> &'static Running {
    static RUNNING: OnceLock<Running> = OnceLock::new();
    let running = RUNNING.get_or_init(|| {
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_secs(1));
            let running = RUNNING.get().unwrap().lock().unwrap();
            if let Some((_, text)) = running.values().find(|(since, _)| since.elapsed() > Duration::from_secs(30)) {
                eprintln!("this input ran for more than 30 s:\n{text:?}");
                std::process::abort();
            }
        });
        Mutex::new(HashMap::new())
    });
    running.lock().unwrap().insert(std::thread::current().id(), (Instant::now(), text.to_string()));
    running
}

/// Compiles, renders the diagnostics, and evaluates what compiles at a few points under tight
/// limits; every outcome but a panic is fine, and a NaN value always comes with a fault.
fn exercise(text: &str) {
    let running = watch(text);
    check_one(text);
    running.lock().unwrap().remove(&std::thread::current().id());
}

fn check_one(text: &str) {
    let source = SourceFile::new("fuzz.hf", text);
    let compiled = compile(&source);
    let rendered = source.render_all(&compiled.diagnostics);
    assert!(compiled.program.is_some() || rendered.contains(": error: "));
    if let Some(program) = compiled.program {
        let limits = Limits { max_steps: 20_000, ..Limits::default() };
        for object in 0..program.objects.len().min(3) {
            for x in [[0.0, 0.0, 0.0], [1.5, -2.0, 0.25], [1e6, -1e-7, f64::NAN]] {
                let e = evaluate(&program, object, &x, &[0.5, -1.0], limits);
                assert!(e.fault.is_some() || !e.f.is_nan());
                assert_eq!(e.s.len(), program.objects[object].s_dim());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_models_never_panic(seed in any::<prop::sample::Index>(), mutations in prop::collection::vec(mutation(), 1..6)) {
        let seeds = seeds();
        let mut text = seeds[seed.index(seeds.len())].clone();
        for m in &mutations {
            apply(&mut text, m);
        }
        exercise(&text);
    }

    #[test]
    fn random_token_soups_never_panic(pieces in prop::collection::vec(0..PIECES.len(), 0..80)) {
        let text: Vec<&str> = pieces.iter().map(|&p| PIECES[p]).collect();
        exercise(&format!("m(x[3], a[2], s[2]) {{ {} m = 1; }}", text.join(" ")));
        exercise(&text.join(" "));
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        exercise(&text);
    }
}
