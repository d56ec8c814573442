//! Robustness: no input makes a reader panic. Valid files are truncated at
//! every byte offset and mutated one byte at a time; every variant must give
//! `Ok` or `Err`. (A panic here would be a crash of the whole analysis on a bad
//! export, which the architecture rules out: user input never panics.)

mod common;
use common::{HB, MATRICES, TABLE};

use std::panic::{catch_unwind, AssertUnwindSafe};

use gearvib_mtx::{
    read_harwell_boeing, read_matrix_market, read_matrix_market_bytes, Duplicates, NodeTable, ReadOptions,
};

/// Bytes that turn valid tokens into edge cases: digits, signs, separators,
/// line breaks, comment starts, exponent letters, non-ASCII and NUL.
const MUTATIONS: &[u8] = b"0 9\n\r\t-+.eED%,#x\x00\xff\xc3";

fn variants(text: &str) -> Vec<Vec<u8>> {
    let bytes = text.as_bytes();
    let mut out: Vec<Vec<u8>> = (0..=bytes.len()).map(|i| bytes[..i].to_vec()).collect();
    for i in 0..bytes.len() {
        for &m in MUTATIONS {
            if bytes[i] != m {
                let mut v = bytes.to_vec();
                v[i] = m;
                out.push(v);
            }
        }
        // Deleting and doubling a byte shift everything after it.
        let mut v = bytes.to_vec();
        v.remove(i);
        out.push(v);
        let mut v = bytes.to_vec();
        v.insert(i, bytes[i]);
        out.push(v);
    }
    out
}

#[test]
fn matrix_market_reader_never_panics() {
    let options = [
        ReadOptions::default(),
        ReadOptions::permissive(),
        ReadOptions { duplicates: Duplicates::Sum, symmetry_tolerance: Some(0.0), ..ReadOptions::default() },
    ];
    let mut count = 0;
    for text in MATRICES {
        // The unmodified file is valid under the default options.
        read_matrix_market_bytes(text.as_bytes(), "valid", &options[0]).unwrap();
        for v in variants(text) {
            for opts in &options {
                let r = catch_unwind(AssertUnwindSafe(|| {
                    let a = read_matrix_market_bytes(&v, "variant", opts).map(|m| m.check().map(|()| m));
                    let b = read_matrix_market(&v[..], "variant", opts).map(|m| m.check().map(|()| m));
                    // Both entry points agree on the outcome, and what they accept is valid.
                    match (a, b) {
                        (Ok(a), Ok(b)) => assert_eq!(a.unwrap(), b.unwrap()),
                        (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                        (a, b) => panic!("readers disagree: {a:?} vs {b:?}"),
                    }
                }));
                assert!(r.is_ok(), "panic on input {:?}", String::from_utf8_lossy(&v));
                count += 1;
            }
        }
    }
    assert!(count > 10_000, "{count}");
}

#[test]
fn node_table_reader_never_panics() {
    NodeTable::read(TABLE.as_bytes(), "valid", Some(9)).unwrap();
    for v in variants(TABLE) {
        for n_dof in [None, Some(9), Some(3)] {
            let r = catch_unwind(AssertUnwindSafe(|| {
                if let Ok(t) = NodeTable::read(&v[..], "variant", n_dof) {
                    let _ = t.check_against(9);
                    let mut out = Vec::new();
                    t.write(&mut out, &[]).unwrap();
                    assert_eq!(NodeTable::read(&out[..], "again", None).unwrap(), t);
                }
            }));
            assert!(r.is_ok(), "panic on input {:?}", String::from_utf8_lossy(&v));
        }
    }
}

#[test]
fn harwell_boeing_reader_never_panics() {
    read_harwell_boeing(HB.as_bytes(), "valid", &ReadOptions::default()).unwrap();
    for v in variants(HB) {
        for opts in [ReadOptions::default(), ReadOptions::permissive()] {
            let r = catch_unwind(AssertUnwindSafe(|| {
                if let Ok(m) = read_harwell_boeing(&v[..], "variant", &opts) {
                    m.check().unwrap();
                }
            }));
            assert!(r.is_ok(), "panic on input {:?}", String::from_utf8_lossy(&v));
        }
    }
}
