//! Memory accounted by bytes: the caches of compiled models and of slides stay within their
//! byte budgets however many different heavy models are asked for, measured by counting every
//! byte this process has allocated and not freed (the server runs in the test's process).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::json;
use server::ServerLimits;

/// The system allocator, counting the bytes live.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, layout, new_size) };
        if !q.is_null() {
            LIVE.fetch_add(new_size, Ordering::Relaxed);
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        q
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn live() -> usize {
    LIVE.load(Ordering::Relaxed)
}

/// Item 2 of issue 13, scaled down: a small model whose loop of `steps` depends on the point,
/// so it compiles to a long tape, told apart by its comment.
fn looping(steps: usize, comment: usize) -> String {
    format!(
        "-- variant {comment}\nwaves(x[3], a[1])\n{{\n  t = 0;\n  i = 0;\n  while i < {steps} loop\n    t = sin(t * 1.0001 + i * x[2]);\n    i = i + 1;\n  endloop;\n  waves = t + x[1];\n}}\n"
    )
}

const MB: usize = 1 << 20;

#[test]
fn many_different_heavy_decks_keep_the_caches_within_their_budgets() {
    let limits = ServerLimits { compiled_bytes: 20 * MB, slide_cache_bytes: 20 * MB, ..ServerLimits::default() };
    let server = common::start_with(limits);
    assert_eq!(server.get("/api/health").status, 200);
    // Warm up what every request allocates once (the runtime's threads, the store).
    let warm = server.post("/api/slides", &json!({ "source": looping(10, 0), "grid": [4, 4], "size": [32, 32] }));
    assert_eq!(warm.status, 200);
    let base = live();
    let mut peak = 0;
    for k in 1..=16 {
        let deck =
            server.post("/api/slides", &json!({ "source": looping(20000, k), "grid": [4, 4], "size": [32, 32] }));
        assert_eq!(deck.status, 200, "{}", String::from_utf8_lossy(&deck.body));
        // Images of a light model meanwhile, which the budget counts too.
        let ball = server.post("/api/slides", &json!({ "source": common::BALL, "grid": [8, 8], "size": [48, 48] }));
        let key = ball.json()["key"].as_str().unwrap().to_string();
        let slide = server.get(&format!("/api/slides/{key}/{}/{}", k % 8, k / 8));
        assert_eq!((slide.status, slide.content_type.as_str()), (200, "image/jpeg"));
        peak = peak.max(live().saturating_sub(base));
    }
    // Each model's tape of 100,000 operations holds about 8.5 MB: sixteen held would be 136 MB.
    // The two caches hold at most their budgets and each the model just used (the same one).
    let bound = 40 * MB + 9 * MB + 8 * MB;
    assert!(peak < bound, "{} MB live at the peak, over {} MB", peak / MB, bound / MB);
    let health = server.get("/api/health").json();
    let memory = &health["memory"];
    let (compiled, slides) = (memory["compiled_bytes"].as_u64().unwrap(), memory["slide_bytes"].as_u64().unwrap());
    assert!(compiled > 0 && compiled as usize <= 20 * MB + 9 * MB, "{memory}");
    assert!(slides > 0 && slides as usize <= 20 * MB + 9 * MB, "{memory}");
}
