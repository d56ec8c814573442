//! Property-based fuzzing of the Matrix Market, Harwell–Boeing and node-table readers with
//! proptest, on stable Rust. Each case takes a valid file and applies 1–4 random mutations:
//! bytes replaced, inserted or deleted, tokens replaced by hostile ones (huge, negative,
//! NaN-like numbers, Fortran formats, non-ASCII), lines duplicated or dropped, truncation.
//!
//! Properties: no reader panics; each returns `Ok` (and then a matrix that passes its own
//! `check`) or an `Err` with a non-empty message; the two Matrix Market entry points agree;
//! and no case allocates more than [`BUDGET`] (a counting global allocator measures the peak
//! of live heap bytes, as in no_large_allocation.rs).
//!
//! In CI each target runs a fixed number of cases (`DEFAULT_CASES`); for a longer run:
//!
//! ```text
//! PROPTEST_CASES=20000 cargo test --release -p gearvib-mtx --test fuzz
//! ```
//!
//! Failing inputs are shrunk and their seeds kept in `tests/fuzz.regressions` (committed).

mod common;
use common::{HB, MATRICES, TABLE};

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use gearvib_mtx::{read_harwell_boeing, read_matrix_market, read_matrix_market_bytes, NodeTable, ReadOptions};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

/// Counts live heap bytes per thread, so a peak measured on one test thread is not raised
/// by what proptest or another test allocates on the others (the readers run on the
/// calling thread).
struct Counting;

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let _ = LIVE.try_with(|live| {
                let now = live.get() + layout.size();
                live.set(now);
                let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
            });
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        let _ = LIVE.try_with(|live| live.set(live.get().wrapping_sub(layout.size())));
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Peak additional heap use of `f` on this thread, in bytes, and its result.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    let r = f();
    (r, PEAK.with(Cell::get).wrapping_sub(base))
}

/// Peak heap one read may use: the readers' 1 MiB line buffers and initial entry storage
/// with room to spare (the budget of no_large_allocation.rs).
const BUDGET: usize = 4 << 20;

/// Cases per target in CI, unless `PROPTEST_CASES` says otherwise.
const DEFAULT_CASES: u32 = 10000;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(DEFAULT_CASES);
    ProptestConfig {
        cases,
        max_shrink_iters: 2000,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("regressions"))),
        ..ProptestConfig::default()
    }
}

/// Tokens at the edges of what the readers parse.
fn hostile_token() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        any::<u64>().prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        prop::sample::select(vec![
            "0",
            "-1",
            "1000000000000",
            "18446744073709551616",
            "4294967296",
            "nan",
            "NaN",
            "inf",
            "-Infinity",
            "1e400",
            "1D+400",
            "-0",
            "+",
            "-",
            ".",
            "e5",
            "1e",
            "%%MatrixMarket",
            "%",
            "#",
            ",",
            "(",
            ")",
            "(99999I14)",
            "(0E26.16)",
            "(1P,3E26.16)",
            "(I0)",
            "(26E0.0)",
            "RUA",
            "CSA",
            "PSA",
            "RSA",
            "RRA",
            "complex",
            "hermitian",
            "skew-symmetric",
            "pattern",
            "array",
            "coordinate",
            "\u{00e9}",
            "\u{feff}",
        ])
        .prop_map(str::to_string),
        "[\\PC]{0,12}",
        (1usize..5000).prop_map(|n| "9".repeat(n)),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    Byte(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    /// Replaces the whitespace-separated token nearest after `pos`.
    Token(usize, String),
    DuplicateLine(usize),
    DeleteLine(usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        2 => (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(p, v)| Mutation::Insert(p, v)),
        1 => (any::<usize>(), 1usize..40).prop_map(|(p, n)| Mutation::Delete(p, n)),
        5 => (any::<usize>(), hostile_token()).prop_map(|(p, t)| Mutation::Token(p, t)),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(bytes: &[u8], m: &Mutation) -> Vec<u8> {
    let mut v = bytes.to_vec();
    let at = |p: usize| p % (v.len() + 1);
    let line_bounds = |v: &[u8], p: usize| {
        let starts: Vec<usize> =
            std::iter::once(0).chain(v.iter().enumerate().filter(|(_, &b)| b == b'\n').map(|(i, _)| i + 1)).collect();
        let i = p % starts.len();
        let end = starts.get(i + 1).copied().unwrap_or(v.len());
        (starts[i], end)
    };
    match m {
        Mutation::Byte(p, b) => {
            if !v.is_empty() {
                let i = p % v.len();
                v[i] = *b;
            }
        }
        Mutation::Insert(p, ins) => {
            let i = at(*p);
            v.splice(i..i, ins.iter().copied());
        }
        Mutation::Delete(p, n) => {
            let i = at(*p);
            let j = (i + n).min(v.len());
            v.drain(i..j);
        }
        Mutation::Token(p, t) => {
            let mut i = at(*p);
            while i < v.len() && v[i].is_ascii_whitespace() {
                i += 1;
            }
            while i > 0 && !v[i - 1].is_ascii_whitespace() {
                i -= 1;
            }
            let mut j = i;
            while j < v.len() && !v[j].is_ascii_whitespace() {
                j += 1;
            }
            v.splice(i..j, t.bytes());
        }
        Mutation::DuplicateLine(p) => {
            let (a, b) = line_bounds(&v, *p);
            let line = v[a..b].to_vec();
            v.splice(a..a, line);
        }
        Mutation::DeleteLine(p) => {
            let (a, b) = line_bounds(&v, *p);
            v.drain(a..b);
        }
        Mutation::Truncate(p) => v.truncate(at(*p)),
    }
    v
}

fn mutated(base: &str, mutations: &[Mutation]) -> Vec<u8> {
    mutations.iter().fold(base.as_bytes().to_vec(), |v, m| apply(&v, m))
}

/// Runs `f` alone, catching a panic and measuring its peak heap use.
fn guarded(input: &[u8], f: impl FnOnce() -> Result<(), String>) -> Result<(), TestCaseError> {
    let (r, peak) = peak_of(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    let why = match r {
        Err(p) => {
            let msg = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
            Some(format!("panic: {msg:?}"))
        }
        Ok(Err(e)) => Some(e),
        Ok(Ok(())) if peak > BUDGET => Some(format!("peak heap {peak} bytes")),
        Ok(Ok(())) => None,
    };
    match why {
        Some(why) => Err(TestCaseError::fail(format!("{why}\n--- input ---\n{:?}", String::from_utf8_lossy(input)))),
        None => Ok(()),
    }
}

fn nonempty(msg: String) -> Result<String, String> {
    if msg.trim().is_empty() {
        Err("an error with an empty message".to_string())
    } else {
        Ok(msg)
    }
}

fn options() -> impl Strategy<Value = ReadOptions> {
    prop_oneof![Just(ReadOptions::default()), Just(ReadOptions::permissive())]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn matrix_market_readers_agree_and_fail_cleanly(
        which in 0..MATRICES.len(),
        mutations in prop::collection::vec(mutation(), 1..5),
        opts in options(),
    ) {
        let v = mutated(MATRICES[which], &mutations);
        guarded(&v, || {
            let a = read_matrix_market_bytes(&v, "fuzz", &opts);
            let b = read_matrix_market(&v[..], "fuzz", &opts);
            match (a, b) {
                (Ok(a), Ok(b)) => {
                    a.check().map_err(|e| format!("an accepted matrix fails its check: {e}"))?;
                    if a != b {
                        return Err("the two entry points read different matrices".into());
                    }
                }
                (Err(a), Err(b)) => {
                    let (a, b) = (nonempty(a.to_string())?, nonempty(b.to_string())?);
                    if a != b {
                        return Err(format!("the two entry points disagree: {a} / {b}"));
                    }
                }
                (a, b) => return Err(format!("one entry point accepts, one refuses: {a:?} / {b:?}")),
            }
            Ok(())
        })?;
    }

    #[test]
    fn harwell_boeing_reader_fails_cleanly(
        mutations in prop::collection::vec(mutation(), 1..5),
        opts in options(),
    ) {
        let v = mutated(HB, &mutations);
        guarded(&v, || match read_harwell_boeing(&v[..], "fuzz", &opts) {
            Ok(m) => m.check().map_err(|e| format!("an accepted matrix fails its check: {e}")),
            Err(e) => nonempty(e.to_string()).map(drop),
        })?;
    }

    #[test]
    fn node_table_reader_fails_cleanly(
        mutations in prop::collection::vec(mutation(), 1..5),
        n_dof in prop_oneof![Just(None), Just(Some(9)), Just(Some(3)), (0usize..1_000_000_000).prop_map(Some)],
    ) {
        let v = mutated(TABLE, &mutations);
        guarded(&v, || match NodeTable::read(&v[..], "fuzz", n_dof) {
            Ok(t) => {
                if let Err(e) = t.check_against(9) {
                    nonempty(e.to_string())?;
                }
                let mut out = Vec::new();
                t.write(&mut out, &[]).map_err(|e| format!("an accepted table fails to write: {e}"))?;
                match NodeTable::read(&out[..], "again", None) {
                    Ok(again) if again == t => Ok(()),
                    other => Err(format!("an accepted table does not read back: {other:?}")),
                }
            }
            Err(e) => nonempty(e.to_string()).map(drop),
        })?;
    }
}

#[test]
fn the_unmutated_files_are_accepted() {
    for text in MATRICES {
        read_matrix_market_bytes(text.as_bytes(), "valid", &ReadOptions::default()).unwrap().check().unwrap();
    }
    read_harwell_boeing(HB.as_bytes(), "valid", &ReadOptions::default()).unwrap().check().unwrap();
    NodeTable::read(TABLE.as_bytes(), "valid", Some(9)).unwrap();
}
