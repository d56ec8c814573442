//! Property-based fuzzing, with proptest on stable Rust, of the NPY reader behind
//! `simulate --continue DIR` (`read_npy_vector`, which reads `final_state.npy`; fuzzed
//! through `read_npy_vector_bytes`, the in-memory function it calls). Each case builds an
//! NPY file (a valid one as gearvib writes it, or one with a random header: version,
//! declared header length, descr, byte order, shape) and applies 0–4 byte mutations.
//!
//! Properties: the reader never panics; it returns `Ok` (a vector whose values the file
//! holds) or an `Err` with a non-empty message; and no case allocates more than four times
//! the file's size plus 64 KiB (a counting global allocator measures the peak of live heap
//! bytes).
//!
//! In CI the target runs a fixed number of cases (`DEFAULT_CASES`); for a longer run:
//!
//! ```text
//! PROPTEST_CASES=20000 cargo test --release -p gearvib-output --test fuzz_npy
//! ```
//!
//! Failing inputs are shrunk and their seeds kept in `tests/fuzz_npy.regressions`
//! (committed); the crashes found are kept as deterministic tests at the end of this file.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::sync::OnceLock;

use gearvib_output::{read_npy_vector, read_npy_vector_bytes, write_npy_vector};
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

/// Cases in CI, unless `PROPTEST_CASES` says otherwise.
const DEFAULT_CASES: u32 = 5000;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(DEFAULT_CASES);
    ProptestConfig {
        cases,
        max_shrink_iters: 2000,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("regressions"))),
        ..ProptestConfig::default()
    }
}

/// An NPY file: magic, version, header length (as declared, maybe wrong), header, data.
fn npy(version: u8, declared: Option<u32>, header: &str, data: &[u8]) -> Vec<u8> {
    let mut out = b"\x93NUMPY".to_vec();
    out.extend([version, 0]);
    let len = declared.unwrap_or(header.len() as u32);
    if version == 1 {
        out.extend((len as u16).to_le_bytes());
    } else {
        out.extend(len.to_le_bytes());
    }
    out.extend(header.as_bytes());
    out.extend(data);
    out
}

/// Reads `bytes` and checks the properties; returns a description of a violation.
fn check(bytes: &[u8]) -> Result<(), String> {
    let (r, peak) = peak_of(|| std::panic::catch_unwind(|| read_npy_vector_bytes(bytes, Path::new("final_state.npy"))));
    let budget = 4 * bytes.len() + (64 << 10);
    match r {
        Err(p) => {
            let msg = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
            Err(format!("panic: {msg:?}"))
        }
        Ok(_) if peak > budget => Err(format!("peak heap {peak} bytes for a file of {} bytes", bytes.len())),
        Ok(Ok(v)) if v.len() * 8 > bytes.len() => {
            Err(format!("{} values from a file of {} bytes", v.len(), bytes.len()))
        }
        Ok(Err(e)) if e.to_string().trim().is_empty() => Err("an error with an empty message".into()),
        Ok(_) => Ok(()),
    }
}

fn descr() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "'<f8'",
            "'>f8'",
            "'|f8'",
            "'<f4'",
            "'<i8'",
            "'|u1'",
            "'|O'",
            "'<c16'",
            "'|V8'",
            "'<M8[s]'",
            "'S10'",
            "'<U3'",
            "[('a', '<f8')]",
            "[('a', '<f8', (2, 3))]",
            "[]",
            "''",
            "1",
            "None",
        ])
        .prop_map(str::to_string),
        "'[\\PC]{0,6}'",
    ]
}

fn shape() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u64..64).prop_map(|n| format!("({n},)")),
        any::<u64>().prop_map(|n| format!("({n},)")),
        prop::collection::vec(any::<u64>(), 0..4)
            .prop_map(|d| format!("({})", d.iter().map(u64::to_string).collect::<Vec<_>>().join(", "))),
        prop::collection::vec(0u64..5, 0..4)
            .prop_map(|d| format!("({},)", d.iter().map(u64::to_string).collect::<Vec<_>>().join(", "))),
        (1usize..3000).prop_map(|n| format!("{}3{}", "(".repeat(n), ",)".repeat(n))),
        (1usize..3000).prop_map(|n| format!("{}{}", "[".repeat(n), "]".repeat(n))),
        prop::sample::select(vec!["(-1,)", "(1.5,)", "()", "[3]", "3", "(3", "('3',)", "(0x10,)", "(1e3,)"])
            .prop_map(str::to_string),
    ]
}

fn header() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (descr(), any::<bool>(), shape()).prop_map(|(d, f, s)| {
            format!("{{'descr': {d}, 'fortran_order': {}, 'shape': {s}, }}", if f { "True" } else { "False" })
        }),
        1 => (shape(), descr()).prop_map(|(s, d)| format!("{{'shape': {s}, 'descr': {d}, 'fortran_order': False}}")),
        1 => "[\\PC]{0,80}",
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    Byte(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        1 => (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(p, v)| Mutation::Insert(p, v)),
        1 => (any::<usize>(), 1usize..16).prop_map(|(p, n)| Mutation::Delete(p, n)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(mut v: Vec<u8>, m: &Mutation) -> Vec<u8> {
    let at = |p: usize, v: &Vec<u8>| p % (v.len() + 1);
    match m {
        Mutation::Byte(p, b) => {
            if !v.is_empty() {
                let i = p % v.len();
                v[i] = *b;
            }
        }
        Mutation::Insert(p, ins) => {
            let i = at(*p, &v);
            v.splice(i..i, ins.iter().copied());
        }
        Mutation::Delete(p, n) => {
            let i = at(*p, &v);
            let j = (i + n).min(v.len());
            v.drain(i..j);
        }
        Mutation::Truncate(p) => {
            let i = at(*p, &v);
            v.truncate(i);
        }
    }
    v
}

/// The bytes `write_npy_vector` writes for `values`.
fn written(values: &[f64]) -> Vec<u8> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join(format!("gearvib-fuzz-npy-{}-{:?}.npy", std::process::id(), std::thread::current().id()));
    write_npy_vector(&path, values).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    bytes
}

/// The same bytes as [`written`], without a file per case (the writer syncs each file): the
/// headers `write_npy_vector` writes for lengths 0..40, taken once, then the values.
fn written_fast(values: &[f64]) -> Vec<u8> {
    static HEADERS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    let headers = HEADERS.get_or_init(|| (0..40).map(|n| written(&vec![0.0; n])[..].to_vec()).collect());
    let zeros = &headers[values.len()];
    let mut out = zeros[..zeros.len() - 8 * values.len()].to_vec();
    out.extend(values.iter().flat_map(|x| x.to_le_bytes()));
    out
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn npy_state_reader_fails_cleanly(
        version in prop_oneof![Just(1u8), Just(2u8), Just(3u8), any::<u8>()],
        declared in prop_oneof![3 => Just(None), 1 => any::<u32>().prop_map(Some)],
        header in header(),
        data in prop::collection::vec(any::<u8>(), 0..200),
        mutations in prop::collection::vec(mutation(), 0..5),
    ) {
        let bytes = mutations.iter().fold(npy(version, declared, &header, &data), apply);
        if let Err(why) = check(&bytes) {
            return Err(TestCaseError::fail(format!("{why}\n--- input ---\n{bytes:?}")));
        }
    }

    #[test]
    fn mutated_written_states_fail_cleanly(
        values in prop::collection::vec(any::<f64>(), 0..40),
        mutations in prop::collection::vec(mutation(), 1..5),
    ) {
        let bytes = mutations.iter().fold(written_fast(&values), apply);
        if let Err(why) = check(&bytes) {
            return Err(TestCaseError::fail(format!("{why}\n--- input ---\n{bytes:?}")));
        }
    }
}

#[test]
fn written_states_read_back() {
    let values = [1.5, -0.0, f64::MAX, f64::MIN_POSITIVE, 3e-300];
    let bytes = written(&values);
    let back = read_npy_vector_bytes(&bytes, Path::new("s.npy")).unwrap();
    assert_eq!(back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), values.map(f64::to_bits).to_vec());
    assert_eq!(written_fast(&values), bytes);
    // The path-based reader gives the same.
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("gearvib-npy-back-{}.npy", std::process::id()));
    write_npy_vector(&path, &values).unwrap();
    assert_eq!(read_npy_vector(&path).unwrap().len(), 5);
    std::fs::remove_file(&path).unwrap();
    // Big-endian files are read too.
    let be = npy(1, None, "{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }", &2.5f64.to_be_bytes());
    assert_eq!(read_npy_vector_bytes(&be, Path::new("be.npy")).unwrap(), vec![2.5]);
}

// Regression cases: inputs the fuzzer found (or that the found class covers), run always.

/// Found by `npy_state_reader_fails_cleanly` (seed in fuzz_npy.regressions): a version-2
/// header declaring more bytes than the file holds made the NPY parser allocate the declared
/// length before reading it (66 kB for a 98-byte file; up to 4 GiB for a 12-byte one).
#[test]
fn a_header_longer_than_the_file_is_refused_without_allocating_it() {
    let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (0,), }";
    for declared in [66057, u32::MAX] {
        let bytes = npy(2, Some(declared), header, &[0; 29]);
        check(&bytes).unwrap();
        let e = read_npy_vector_bytes(&bytes, Path::new("final_state.npy")).unwrap_err().to_string();
        assert!(e.contains(&declared.to_string()) && e.contains("final_state.npy"), "{e}");
    }
}

/// A shape whose product overflows `u64` (npyz multiplies the dimensions unchecked, a
/// panic in a debug build) is refused before the NPY parser sees it.
#[test]
fn a_shape_whose_size_overflows_is_refused() {
    let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296, 16), }";
    let bytes = npy(1, None, header, &[0; 16]);
    check(&bytes).unwrap();
    let e = read_npy_vector_bytes(&bytes, Path::new("s.npy")).unwrap_err().to_string();
    assert!(e.contains("1-D"), "{e}");
}

/// Deeply nested brackets in the header are refused before the (recursive) Python-literal
/// parser sees them.
#[test]
fn deeply_nested_headers_are_refused() {
    let n = 1500;
    let header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {}1{}, }}", "(".repeat(n), ",)".repeat(n));
    let bytes = npy(1, None, &header, &[0; 8]);
    check(&bytes).unwrap();
    let e = read_npy_vector_bytes(&bytes, Path::new("s.npy")).unwrap_err().to_string();
    assert!(e.contains("deep"), "{e}");
}

/// A 1-D shape declaring more values than the file holds is refused with both numbers.
#[test]
fn a_shape_larger_than_the_data_is_refused() {
    let bytes = npy(1, None, "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }", &[0; 8]);
    check(&bytes).unwrap();
    let e = read_npy_vector_bytes(&bytes, Path::new("s.npy")).unwrap_err().to_string();
    assert!(e.contains("1000000000000"), "{e}");
}
