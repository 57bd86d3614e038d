//! Robustness: random and mutated programs (mutations of every example and corpus file) never
//! make the lexer, parser, checker, renderer of diagnostics or interpreter panic, hang or
//! overflow. The budget is `WRMR_FUZZ_CASES` cases per property (default 1500 in CI).

mod mutate;

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};
use std::thread::ThreadId;
use std::time::{Duration, Instant};

use hyperfun::interp::{evaluate, Limits};
use hyperfun::{compile, SourceFile};
use mutate::{apply, mutation, seeds, PIECES};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("WRMR_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1500)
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
