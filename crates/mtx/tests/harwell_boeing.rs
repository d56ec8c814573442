//! Harwell–Boeing files as ANSYS `HBMAT` and Fortran tools write them: fixed
//! widths, touching numbers, Fortran exponents; and bad files with located
//! errors.

mod common;

use gearvib_mtx::{
    read_harwell_boeing, read_harwell_boeing_file, read_matrix_market_bytes, ErrorKind, ReadOptions, Symmetry,
};

/// A 3×3 symmetric matrix, lower triangle in compressed columns:
/// [[4, -1, 0], [-1, 4, 0], [0, 0, 2]].
const RSA: &str = "\
3x3 test matrix                                                         KEY3    
             4             1             1             2             0
RSA                        3             3             4             0
(4I14)          (4I14)          (3E26.16)           
             1             3             4             5
             1             2             2             3
    4.0000000000000000E+00   -1.0000000000000000E+00    4.0000000000000000E+00
    2.0000000000000000E+00
";

#[test]
fn symmetric_assembled() {
    let dir = common::tmp_dir("hb");
    let path = common::file(&dir, "k.rsa", RSA);
    let m = read_harwell_boeing_file(&path, &ReadOptions::default()).unwrap();
    assert_eq!((m.nrows, m.ncols, m.symmetry, m.nnz()), (3, 3, Symmetry::Symmetric, 4));
    assert_eq!(m.to_dense(), vec![4.0, -1.0, 0.0, -1.0, 4.0, 0.0, 0.0, 0.0, 2.0]);
    assert_eq!(read_harwell_boeing(RSA.as_bytes(), "k.rsa", &ReadOptions::default()).unwrap(), m);
    // The same matrix in Matrix Market form reads to the same triplets.
    let mm = "%%MatrixMarket matrix coordinate real symmetric\n3 3 4\n1 1 4\n2 1 -1\n2 2 4\n3 3 2\n";
    assert_eq!(read_matrix_market_bytes(mm.as_bytes(), "k.mtx", &ReadOptions::default()).unwrap(), m);
}

#[test]
fn unsymmetric_with_touching_numbers_and_fortran_exponents() {
    // [[1, 2], [3, 4]] column-major; values in (1P,3E12.4) with a D exponent and
    // one without exponent letter; fields touch. A right-hand-side line follows the formats.
    let text = "\
unsym                                                                   KEY     
             5             1             1             2             1
RUA                        2             2             4             0
(3I5)           (4I5)           (1P,3E12.4)         (3E12.4)            
F                          1             0
    1    3    5
    1    2    1    2
  1.0000E+00  3.0000D+00  2.0000+000
  4.0000E+00
  9.9999E+00  8.8888E+00
";
    let opts = ReadOptions { symmetry_tolerance: None, ..ReadOptions::default() };
    let m = read_harwell_boeing(text.as_bytes(), "a.rua", &opts).unwrap();
    assert_eq!(m.symmetry, Symmetry::General);
    assert_eq!(m.to_dense(), vec![1.0, 2.0, 3.0, 4.0]);
    // With the default symmetry check the asymmetry is reported at the index line.
    let e = read_harwell_boeing(text.as_bytes(), "a.rua", &ReadOptions::default()).unwrap_err();
    assert_eq!(e.line(), Some(7));
    assert!(e.to_string().contains("a(2, 1) = 3e0 (line 7) but a(1, 2) = 2e0 (line 7)"), "{e}");
    // Touching negative numbers, width 12.
    let touching = text.replace("  1.0000E+00  3.0000D+00  2.0000+000", " -1.0000E+00 -3.0000D+00-2.00000+000");
    let m = read_harwell_boeing(touching.as_bytes(), "t.rua", &opts).unwrap();
    assert_eq!(m.to_dense(), vec![-1.0, -2.0, -3.0, 4.0]);
}

fn bad(text: &str) -> gearvib_mtx::MtxError {
    let e = read_harwell_boeing(text.as_bytes(), "bad.rsa", &ReadOptions::default()).unwrap_err();
    assert_eq!(e.file(), "bad.rsa");
    e
}

#[test]
fn unsupported_types_are_refused_with_a_reason() {
    let e = bad(&RSA.replace("RSA  ", "CSA  "));
    assert!(matches!(e.kind(), ErrorKind::Unsupported { .. }));
    assert_eq!(
        e.to_string(),
        "bad.rsa:3:1: `CSA` matrices are not supported: FE mass, stiffness and damping matrices are real; export a real (R..) matrix"
    );
    let e = bad(&RSA.replace("RSA  ", "RSE  "));
    assert!(e.to_string().contains("`RSE` matrices are not supported: elemental (unassembled)"), "{e}");
    let e = bad(&RSA.replace("RSA  ", "XYZ  "));
    assert!(e.to_string().starts_with("bad.rsa:3: the matrix type is `XYZ`; expected `RSA`"), "{e}");
}

#[test]
fn bad_pointers_indices_values_and_truncation() {
    let e = bad(&RSA.replace(
        "             1             3             4             5",
        "             2             3             4             5",
    ));
    assert_eq!(e.to_string(), "bad.rsa:5: the first column pointer must be 1, found 2");
    let e = bad(&RSA.replace(
        "             1             3             4             5",
        "             1             4             3             5",
    ));
    assert_eq!(e.to_string(), "bad.rsa:5: column pointers must not decrease: pointer 3 is 3 but pointer 2 is 4");
    let e = bad(&RSA.replace(
        "             1             3             4             5",
        "             1             3             4             6",
    ));
    assert_eq!(e.to_string(), "bad.rsa:5: the last column pointer must be NNZERO + 1 = 5, found 6");
    let e = bad(&RSA.replace(
        "             1             2             2             3",
        "             1             2             2             4",
    ));
    assert_eq!(
        e.to_string(),
        "bad.rsa:6:56: row index 4 is out of range: the matrix has 3 rows, so it must lie in 1..=3"
    );
    let e = bad(&RSA.replace(
        "             1             2             2             3",
        "             1             2             1             3",
    ));
    assert!(matches!(e.kind(), ErrorKind::AboveDiagonal { row: 1, col: 2 }), "{e}");
    assert_eq!((e.line(), e.column()), (Some(6), Some(42)));
    let e = bad(&RSA.replace("    2.0000000000000000E+00", "                       NaN"));
    assert_eq!(
        e.to_string(),
        "bad.rsa:8:24: the value `NaN` is not finite; FE matrices and coordinates must hold finite numbers"
    );
    let cut = &RSA[..RSA.rfind("    2.0000").unwrap()];
    let e = bad(cut);
    assert_eq!(e.to_string(), "bad.rsa:8: the file ends in the value section after 3 of 4 values");
    let e = bad(&RSA.replace("(3E26.16)", "(3A26)   "));
    assert_eq!(
        e.to_string(),
        "bad.rsa:4: cannot read the value format `(3A26)`: expected a real format such as `(4E20.12)`"
    );
    let e = bad("");
    assert_eq!(
        e.to_string(),
        "bad.rsa:1: the file is empty; expected the header `title (A72) and key (A8) of a Harwell–Boeing file`"
    );
    let e = bad(&RSA.replace(
        "RSA                        3             3             4             0",
        "RSA                        3             3",
    ));
    assert!(
        e.to_string()
            .starts_with("bad.rsa:3: expected 3 to 4 integers (NROW, NCOL, NNZERO, NELTVL) on header line 3, found 2"),
        "{e}"
    );
    // A declared size of 10^12 is refused before allocation.
    let e = bad(&RSA.replace(
        "RSA                        3             3             4",
        "RSA            1000000000000 1000000000000 1000000000000",
    ));
    assert_eq!(
        e.to_string(),
        "bad.rsa:3: the number of rows is 1000000000000, more than the largest accepted dimension 2147483647"
    );
}
