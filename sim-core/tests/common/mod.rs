//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test file uses a part

/// Runs `f` on a pool of `threads` threads.
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// `json` is refused with an error naming `field` whose message mentions `what`.
pub fn assert_refused(json: &str, field: &str, what: &str) {
    let e = sim_core::RunConfig::from_json(json).unwrap_err();
    assert_eq!(e.field, field, "{json}: {e}");
    assert!(e.message.contains(what), "{json}: {e}");
}
