//! Property-based fuzzing of the model parser and validator (`Model::from_toml_str`) with
//! proptest, on stable Rust. Each case takes a valid model (tests/data/*.toml and the
//! repository's examples/*.toml) and applies 1–4 random mutations: byte and character
//! changes, insertions of hostile TOML fragments (huge, negative and NaN-like numbers, deep
//! nesting, unicode, very long keys), values replaced, tables swapped, ranges deleted.
//!
//! Properties: loading never panics; an error carries at least one diagnostic and a non-empty
//! message; an accepted model renders back to TOML that loads again; and no case allocates
//! more than [`BUDGET`] (a counting global allocator measures the peak of live heap bytes).
//!
//! In CI the targets run a fixed number of cases (`DEFAULT_CASES`); for a longer run:
//!
//! ```text
//! PROPTEST_CASES=20000 cargo test --release -p gearvib-model --test fuzz
//! ```
//!
//! Failing inputs are shrunk and their seeds kept in `tests/fuzz.regressions` (committed);
//! crashes found are also kept as deterministic tests at the end of this file.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::sync::OnceLock;

use gearvib_model::Model;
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

/// Peak heap a single load may use: far above what a model of a few KiB needs, far below
/// what a size taken from the input unchecked (10^12 nodes, say) would ask for.
const BUDGET: usize = 64 << 20;

/// Cases per target in CI, unless `PROPTEST_CASES` says otherwise.
const DEFAULT_CASES: u32 = 3000;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(DEFAULT_CASES);
    ProptestConfig {
        cases,
        max_shrink_iters: 2000,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("regressions"))),
        ..ProptestConfig::default()
    }
}

fn sources() -> &'static [String] {
    static SOURCES: OnceLock<Vec<String>> = OnceLock::new();
    SOURCES.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut out = Vec::new();
        for dir in [root.join("tests/data"), root.join("../../examples")] {
            let mut paths: Vec<_> = std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect();
            paths.sort();
            out.extend(paths.iter().map(|p| std::fs::read_to_string(p).unwrap()));
        }
        assert!(out.len() >= 5, "the valid models to mutate: {}", out.len());
        out
    })
}

/// Loads `src` and checks the properties; returns a description of a violation.
fn check(src: &str) -> Result<(), String> {
    let (result, peak) = peak_of(|| {
        std::panic::catch_unwind(|| match Model::from_toml_str(src, "fuzz.toml") {
            Ok(m) => {
                let _ = m.shaft_speeds();
                let _ = m.gear_speeds();
                let text = m.to_toml_string();
                match Model::from_toml_str(&text, "rendered.toml") {
                    Ok(_) => Ok(()),
                    Err(e) => Err(format!("an accepted model renders to TOML that fails to load: {e}\n{text}")),
                }
            }
            Err(e) if e.is_empty() => Err("an error without diagnostics".to_string()),
            Err(e) if e.to_string().trim().is_empty() || e.0.iter().any(|d| d.to_string().trim().is_empty()) => {
                Err(format!("an empty error message: {e:?}"))
            }
            Err(_) => Ok(()),
        })
    });
    match result {
        Err(p) => {
            let msg = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
            Err(format!("panic: {msg:?}"))
        }
        Ok(Err(e)) => Err(e),
        Ok(Ok(())) if peak > BUDGET => Err(format!("peak heap {peak} bytes")),
        Ok(Ok(())) => Ok(()),
    }
}

/// Numbers and values at the edges of what TOML and the validator accept.
fn hostile_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        prop::sample::select(vec![
            "nan",
            "+nan",
            "-nan",
            "inf",
            "-inf",
            "1e400",
            "-1e400",
            "1e-400",
            "0",
            "-0",
            "-0.0",
            "-1",
            "18446744073709551615",
            "9223372036854775807",
            "-9223372036854775808",
            "0x7fffffff",
            "0o777",
            "0b1",
            "1_000_000_000_000",
            "4294967296",
            "1e12",
            "\"\"",
            "\"ground\"",
            "\"x:y:z\"",
            "\"output:-1\"",
            "[]",
            "{}",
            "true",
            "1979-05-27",
            "07:32:00",
            "'''\n'''",
            "\"\\u0000\"",
            "\"\\uD800\"",
        ])
        .prop_map(str::to_string),
        "[\\PC]{0,40}".prop_map(|s| format!("{s:?}")),
        (1usize..300).prop_map(|n| format!("{}1{}", "[".repeat(n), "]".repeat(n))),
        (1usize..300).prop_map(|n| format!("{}{}", "{a=".repeat(n), "}".repeat(n))),
        (0usize..2000, any::<i32>()).prop_map(|(n, v)| format!("[{}]", vec![v.to_string(); n].join(", "))),
    ]
}

fn hostile_key() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "name",
            "nodes",
            "n",
            "count",
            "modes",
            "t_end",
            "speed",
            "shaft",
            "mesh",
            "bearing",
            "gear",
            "housing",
            "section",
            "analysis",
            "operating",
            "dt",
            "teeth",
            "module",
            "stiffness",
            "length",
            "diameter",
        ])
        .prop_map(str::to_string),
        "[a-z_]{1,12}(\\.[a-z_]{1,12}){0,3}",
        "\"[\\PC]{0,20}\"",
        (1usize..20_000).prop_map(|n| "k".repeat(n)),
    ]
}

fn fragment() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (hostile_key(), hostile_value()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => hostile_key().prop_map(|k| format!("[{k}]")),
        1 => hostile_key().prop_map(|k| format!("[[{k}]]")),
        1 => (1usize..200).prop_map(|n| format!("[{}]", vec!["t"; n].join("."))),
        1 => "[\\PC\\n\\r\\t]{0,30}",
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Replaces the byte at `pos` (the text is repaired to UTF-8 afterwards).
    Byte(usize, u8),
    /// Inserts a character at `pos` (a char boundary at or before it).
    Char(usize, char),
    /// Inserts a line before line `at`.
    Fragment(usize, String),
    /// Replaces the value of the `key = value` line nearest after line `at`.
    Value(usize, String),
    /// Swaps two tables (a `[...]` header line and what follows up to the next one).
    SwapTables(usize, usize),
    /// Deletes `len` bytes at `pos`.
    Delete(usize, usize),
    /// Doubles line `at`.
    Duplicate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        2 => (any::<usize>(), any::<char>()).prop_map(|(p, c)| Mutation::Char(p, c)),
        4 => (any::<usize>(), fragment()).prop_map(|(p, f)| Mutation::Fragment(p, f)),
        5 => (any::<usize>(), hostile_value()).prop_map(|(p, v)| Mutation::Value(p, v)),
        2 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapTables(a, b)),
        1 => (any::<usize>(), 1usize..200).prop_map(|(p, n)| Mutation::Delete(p, n)),
        1 => any::<usize>().prop_map(Mutation::Duplicate),
    ]
}

fn floor_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(src: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = src.lines().map(str::to_string).collect();
    let n = lines.len().max(1);
    match m {
        Mutation::Byte(p, b) => {
            let mut bytes = src.as_bytes().to_vec();
            if !bytes.is_empty() {
                let i = p % bytes.len();
                bytes[i] = *b;
            }
            return String::from_utf8_lossy(&bytes).into_owned();
        }
        Mutation::Char(p, c) => {
            let mut s = src.to_string();
            s.insert(floor_boundary(src, p % (src.len() + 1)), *c);
            return s;
        }
        Mutation::Delete(p, len) => {
            let a = floor_boundary(src, p % (src.len() + 1));
            let b = floor_boundary(src, a + len);
            return format!("{}{}", &src[..a], &src[b..]);
        }
        Mutation::Fragment(at, f) => lines.insert(at % (lines.len() + 1), f.clone()),
        Mutation::Value(at, v) => {
            let start = at % n;
            if let Some(i) = (start..lines.len()).chain(0..start).find(|&i| lines[i].contains(" = ")) {
                let key = lines[i].split_once(" = ").unwrap().0.to_string();
                lines[i] = format!("{key} = {v}");
            }
        }
        Mutation::Duplicate(at) => {
            if !lines.is_empty() {
                let i = at % lines.len();
                lines.insert(i, lines[i].clone());
            }
        }
        Mutation::SwapTables(a, b) => {
            let heads: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].trim_start().starts_with('[')).collect();
            if heads.len() >= 2 {
                let mut blocks: Vec<Vec<String>> = Vec::new();
                let mut prelude = lines[..heads[0]].to_vec();
                for (k, &h) in heads.iter().enumerate() {
                    let end = heads.get(k + 1).copied().unwrap_or(lines.len());
                    blocks.push(lines[h..end].to_vec());
                }
                let (i, j) = (a % blocks.len(), b % blocks.len());
                blocks.swap(i, j);
                prelude.extend(blocks.into_iter().flatten());
                lines = prelude;
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_models_load_or_fail_cleanly(
        which in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(mutation(), 1..5),
    ) {
        let sources = sources();
        let mut src = sources[which.index(sources.len())].clone();
        for m in &mutations {
            src = apply(&src, m);
        }
        if let Err(why) = check(&src) {
            return Err(TestCaseError::fail(format!("{why}\n--- input ---\n{src}")));
        }
    }

    #[test]
    fn fragments_alone_load_or_fail_cleanly(fragments in prop::collection::vec(fragment(), 0..12)) {
        let src = fragments.join("\n");
        if let Err(why) = check(&src) {
            return Err(TestCaseError::fail(format!("{why}\n--- input ---\n{src}")));
        }
    }
}

#[test]
fn the_unmutated_sources_pass_the_checks() {
    for src in sources() {
        check(src).unwrap();
    }
    // The crate's own data file is valid as it is, so mutations start from an accepted model.
    Model::from_toml_str(&sources()[0], "two_shafts.toml").unwrap();
}

// Regression cases: inputs the fuzzer found, run always.

/// Found by the long run of `mutated_models_load_or_fail_cleanly` (seed in fuzz.regressions):
/// a 3 409-byte key holding an array of 1 848 numbers, before `[[mesh]]`, with a `{` inserted
/// somewhere, made loading peak at 82 MB for a 24 kB file: toml's recovery found 2 062 syntax
/// errors, each with the long key in its path. Now at most 50 are listed.
#[test]
fn a_long_key_with_a_long_array_loads_in_bounded_memory() {
    let value = format!("[{}]", vec!["100000000"; 1848].join(", "));
    let mutations = [
        Mutation::Fragment(0, format!("{} = {value}", "k".repeat(3409))),
        Mutation::Fragment(0, "[[mesh]]".to_string()),
        Mutation::Char(2277651815612103362, '{'),
    ];
    // proptest's `Index(14757395258967641293)` (the fraction 0.8) picked the fifth of the five
    // sources of that run: examples/shafts-in-housing.toml. Named here, so that a new example
    // (which shifts the index) leaves the regression input as it was found.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shafts-in-housing.toml");
    let base = std::fs::read_to_string(path).unwrap();
    let src = mutations.iter().fold(base, |s, m| apply(&s, m));
    check(&src).unwrap();
    // The syntax errors past the first 50 are counted, not listed.
    let e = Model::from_toml_str(&src, "fuzz.toml").unwrap_err();
    assert_eq!(e.len(), 51, "{e}");
    assert!(e.to_string().contains("2012 more syntax errors not shown"), "{}", e.0[50]);
}
