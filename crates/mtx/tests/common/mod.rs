//! Helpers shared by the integration tests: test files are written by the tests
//! themselves, into a fresh directory under cargo's temporary directory.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A fresh, empty directory for one test.
pub fn tmp_dir(test: &str) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "gearvib-mtx-{test}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `contents` to `dir/name` and returns the path.
pub fn file(dir: &Path, name: &str, contents: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

/// Valid inputs of every reader (Matrix Market coordinate/array, real/integer, general/
/// symmetric; an assembled Harwell–Boeing RSA file; a node table with free DOF), the seeds
/// that the robustness tests truncate, mutate and fuzz.
pub const MATRICES: [&str; 5] = [
    "%%MatrixMarket matrix coordinate real general\n% comment\n3 3 7\n1 1 4.5\n2 1 -1e-3\n1 2 -1e-3\n2 2 4\n3 2 2.5E+2\n2 3 2.5e2\n3 3 1\n",
    "%%MatrixMarket matrix coordinate real symmetric\n4 4 6\n1 1 1.0\n2 1 -0.5\n2 2 2\n\n3 3 3\n4 3 1D-2\n4 4 9\n",
    "%%MatrixMarket matrix coordinate integer symmetric\n2 2 3\n1 1 7\n2 1 -3\n2 2 12\n",
    "%%MatrixMarket matrix array real symmetric\n3 3\n1\n2\n3\n4\n5\n6\n",
    "%%MatrixMarket matrix array real general\n2 2\n1.5\n0\n0\n-2.5\n",
];

pub const HB: &str = "\
title                                                                   KEY     
             4             1             1             2             0
RSA                        3             3             4             0
(4I14)          (4I14)          (3E26.16)           
             1             3             4             5
             1             2             2             3
    4.0000000000000000E+00   -1.0000000000000000E+00    4.0000000000000000E+00
    2.0000000000000000E+00
";

pub const TABLE: &str = "# c\nnode,x,y,z,ux,uy,uz,rx,ry,rz\n1,0,0,0.125,1,2,3,4,5,6\n2,0.5,-1e-3,0,7,8,9,-,,-\n";
