//! Matrix Market reading and writing through files, as a user's FE export
//! arrives: valid files of every supported kind, round trips, and bad files whose
//! errors must name the file, the line (and column) and say precisely what is
//! wrong.

mod common;

use std::path::{Path, PathBuf};

use gearvib_mtx::{
    read_matrix_market, read_matrix_market_bytes, read_matrix_market_file, validate_pair, write_matrix_market,
    write_matrix_market_file, Duplicates, ErrorKind, MtxError, ReadOptions, SparseMatrix, Symmetry,
};

/// Writes `text` to a fresh file, reads it, expects an error that names the
/// file, and returns the error with the path's display form.
fn bad_with(name: &str, text: &str, opts: &ReadOptions) -> (MtxError, String) {
    let dir = common::tmp_dir("bad");
    let path = common::file(&dir, name, text);
    let e = read_matrix_market_file(&path, opts).expect_err("the file must be refused");
    let shown = path.display().to_string();
    assert_eq!(e.file(), shown, "the error must name the file");
    assert!(e.to_string().starts_with(&shown), "{e}");
    (e, shown)
}

fn bad(name: &str, text: &str) -> (MtxError, String) {
    bad_with(name, text, &ReadOptions::default())
}

/// Asserts the full message `file:line[:column]: message`.
fn assert_message(e: &MtxError, file: &str, line: u64, column: Option<usize>, message: &str) {
    assert_eq!(e.line(), Some(line), "{e}");
    assert_eq!(e.column(), column, "{e}");
    let loc = match column {
        Some(c) => format!("{file}:{line}:{c}"),
        None => format!("{file}:{line}"),
    };
    assert_eq!(e.to_string(), format!("{loc}: {message}"));
}

fn read_ok(name: &str, text: &str, opts: &ReadOptions) -> SparseMatrix {
    let dir = common::tmp_dir("ok");
    let path = common::file(&dir, name, text);
    let m = read_matrix_market_file(&path, opts).unwrap();
    // The stream and in-memory readers must agree with the file reader.
    assert_eq!(read_matrix_market(text.as_bytes(), name, opts).unwrap(), m);
    assert_eq!(read_matrix_market_bytes(text.as_bytes(), name, opts).unwrap(), m);
    m
}

// ---------------------------------------------------------------- valid files

#[test]
fn general_coordinate_with_comments_blank_lines_and_crlf() {
    let text = "%%MatrixMarket matrix coordinate real general\r\n\
                % exported by a test\r\n\
                %\r\n\
                \r\n\
                3 3 5\r\n\
                1 1 2.0\r\n\
                2 1 -1.5e-3\r\n\
                % a comment between entries\r\n\
                1 2 -1.5E-3\r\n\
                \t3   3\t7\r\n\
                2 2 4.0D+00\r\n";
    let m = read_ok("k.mtx", text, &ReadOptions::default());
    assert_eq!((m.nrows, m.ncols, m.symmetry), (3, 3, Symmetry::General));
    assert_eq!(m.rows, vec![0, 1, 0, 2, 1]);
    assert_eq!(m.cols, vec![0, 0, 1, 2, 1]);
    assert_eq!(m.values, vec![2.0, -1.5e-3, -1.5e-3, 7.0, 4.0]);
}

#[test]
fn symmetric_coordinate_keeps_the_lower_triangle_as_stored() {
    let text = "%%MatrixMarket matrix coordinate real symmetric\n3 3 4\n1 1 4\n2 1 -1\n3 2 -2\n3 3 5\n";
    let m = read_ok("m.mtx", text, &ReadOptions::default());
    assert_eq!(m.symmetry, Symmetry::Symmetric);
    assert_eq!(m.nnz(), 4);
    assert_eq!(m.to_dense(), vec![4.0, -1.0, 0.0, -1.0, 0.0, -2.0, 0.0, -2.0, 5.0]);
    let full = m.expand_symmetric();
    assert_eq!((full.symmetry, full.nnz()), (Symmetry::General, 6));
    let mut t = m.to_full_triplets();
    t.sort_by_key(|a| (a.0, a.1));
    assert_eq!(t, vec![(0, 0, 4.0), (0, 1, -1.0), (1, 0, -1.0), (1, 2, -2.0), (2, 1, -2.0), (2, 2, 5.0)]);
}

#[test]
fn banner_words_are_case_insensitive_and_integer_reads_as_real() {
    let text = "%%matrixmarket MATRIX Coordinate INTEGER General\n2 2 2\n1 1 3\n2 2 -4\n";
    let m = read_ok("i.mtx", text, &ReadOptions::default());
    assert_eq!(m.values, vec![3.0, -4.0]);
}

#[test]
fn array_general_is_column_major_and_drops_zeros() {
    // [[1, 3], [2, 4]] column-major; 2 and 3 differ, so no symmetry check.
    let text = "%%MatrixMarket matrix array real general\n% dense\n2 2\n1\n2\n3\n0\n";
    let m = read_ok("a.mtx", text, &ReadOptions { symmetry_tolerance: None, ..ReadOptions::default() });
    assert_eq!(m.symmetry, Symmetry::General);
    assert_eq!(m.to_dense(), vec![1.0, 3.0, 2.0, 0.0]);
    assert_eq!(m.nnz(), 3);
}

#[test]
fn array_general_is_checked_for_symmetry() {
    // [[1, 2], [2, 4]] passes; [[1, 3], [2, 4]] names the lines of a(2,1) and a(1,2).
    let m = read_ok("a.mtx", "%%MatrixMarket matrix array real general\n2 2\n1\n2\n2\n4\n", &ReadOptions::default());
    assert_eq!(m.to_dense(), vec![1.0, 2.0, 2.0, 4.0]);
    let (e, f) = bad("a.mtx", "%%MatrixMarket matrix array real general\n2 2\n1\n2\n3\n4\n");
    assert!(
        e.to_string().starts_with(&format!(
            "{f}:4: the matrix is not symmetric: a(2, 1) = 2e0 (line 4) but a(1, 2) = 3e0 (line 5)"
        )),
        "{e}"
    );
}

#[test]
fn array_symmetric_stores_the_lower_triangle_column_by_column() {
    // Lower triangle of [[1,2,3],[2,4,5],[3,5,6]]: column 1 = 1 2 3, column 2 = 4 5, column 3 = 6.
    let text = "%%MatrixMarket matrix array real symmetric\n3 3\n1\n2\n3\n4\n5\n6\n";
    let m = read_ok("as.mtx", text, &ReadOptions::default());
    assert_eq!(m.symmetry, Symmetry::Symmetric);
    assert_eq!(m.rows, vec![0, 1, 2, 1, 2, 2]);
    assert_eq!(m.cols, vec![0, 0, 0, 1, 1, 2]);
    assert_eq!(m.to_dense(), vec![1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0]);
}

#[test]
fn rectangular_and_unsymmetric_with_permissive_options() {
    let text = "%%MatrixMarket matrix coordinate real general\n2 3 3\n1 3 1\n2 1 5\n1 3 1\n";
    let m = read_ok("r.mtx", text, &ReadOptions::permissive());
    assert_eq!((m.nrows, m.ncols, m.nnz()), (2, 3, 2));
    assert_eq!(m.to_dense(), vec![0.0, 0.0, 2.0, 5.0, 0.0, 0.0]);
}

#[test]
fn symmetry_within_tolerance_is_accepted() {
    // 1e-12 relative difference: rounding in an export, well within 1e-8.
    let text =
        "%%MatrixMarket matrix coordinate real general\n2 2 4\n1 1 1e6\n2 1 -1.000000000001e3\n1 2 -1e3\n2 2 1e6\n";
    assert_eq!(read_ok("s.mtx", text, &ReadOptions::default()).nnz(), 4);
}

// ---------------------------------------------------------------- round trip

/// Values that exercise the shortest round-trip formatting: signed zero,
/// subnormals, extremes, non-terminating binary fractions.
fn tricky_values() -> Vec<f64> {
    vec![
        -0.0,
        0.0,
        1.0 / 3.0,
        -2.0 / 3.0,
        0.1,
        1.2345e-7,
        f64::MAX,
        -f64::MAX,
        f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        2.225073858507201e-308 / 3.0,
        1e300,
        123_456_789.123_456_79,
        2f64.powi(53) + 2.0,
        std::f64::consts::PI * 1e9,
    ]
}

#[test]
fn round_trip_is_bit_exact_for_symmetric_and_general() {
    let dir = common::tmp_dir("roundtrip");
    let vals = tricky_values();
    let n = vals.len();
    // Symmetric: diagonal plus a sub-diagonal, lower triangle, in an unsorted order.
    let (mut rows, mut cols, mut values) = (Vec::new(), Vec::new(), Vec::new());
    for i in (0..n).rev() {
        rows.push(i as u32);
        cols.push(i as u32);
        values.push(vals[i]);
        if i > 0 {
            rows.push(i as u32);
            cols.push(i as u32 - 1);
            values.push(-vals[(i * 7) % n]);
        }
    }
    let sym = SparseMatrix::new(n, n, Symmetry::Symmetric, rows, cols, values).unwrap();
    let general = sym.expand_symmetric();
    for (m, name) in [(&sym, "sym.mtx"), (&general, "gen.mtx")] {
        let path = dir.join(name);
        write_matrix_market_file(&path, m, &["round trip", "second comment line"]).unwrap();
        let back = read_matrix_market_file(&path, &ReadOptions::default()).unwrap();
        assert_eq!(back.symmetry, m.symmetry);
        assert_eq!((back.rows.clone(), back.cols.clone()), (m.rows.clone(), m.cols.clone()));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.values), bits(&m.values), "{name}");
        // And through a stream.
        let mut buf = Vec::new();
        write_matrix_market(&mut buf, m, &[]).unwrap();
        let back2 = read_matrix_market(&buf[..], name, &ReadOptions::default()).unwrap();
        assert_eq!(bits(&back2.values), bits(&m.values));
    }
    // No temporary files are left behind by the atomic write.
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn rectangular_round_trip() {
    let m = SparseMatrix::new(2, 5, Symmetry::General, vec![1, 0], vec![4, 2], vec![1.5, -2.25]).unwrap();
    let mut buf = Vec::new();
    write_matrix_market(&mut buf, &m, &[]).unwrap();
    assert_eq!(read_matrix_market_bytes(&buf, "r", &ReadOptions::permissive()).unwrap(), m);
}

// ---------------------------------------------------------------- bad files

#[test]
fn truncated_file_says_how_many_entries_were_found() {
    let (e, f) = bad("trunc.mtx", "%%MatrixMarket matrix coordinate real symmetric\n4 4 5\n1 1 1\n2 2 1\n3 3 1\n");
    assert!(matches!(e.kind(), ErrorKind::Truncated { declared: 5, found: 3, size_line: 2 }));
    assert_message(&e, &f, 6, None, "the file ends after 3 of the 5 entries declared on line 2");
}

#[test]
fn entry_cut_in_the_middle_of_a_line() {
    let (e, f) = bad("cut.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n1 1 1\n2 2");
    assert_message(&e, &f, 4, None, "expected 3 field(s) (row column value), found 2");
}

#[test]
fn wrong_header() {
    let (e, f) = bad("noheader.mtx", "3 3 1\n1 1 1\n");
    assert!(matches!(e.kind(), ErrorKind::MissingBanner { .. }));
    assert_message(
        &e,
        &f,
        1,
        None,
        "expected the banner `%%MatrixMarket matrix coordinate real general` (or `symmetric`, or `array`) on the first line, found `3 3 1`",
    );
    let (e, f) = bad("short.mtx", "%%MatrixMarket matrix coordinate real\n1 1 1\n1 1 1\n");
    assert!(matches!(e.kind(), ErrorKind::MissingBanner { .. }));
    assert_eq!(e.file(), f);
    let (e, f) = bad("format.mtx", "%%MatrixMarket matrix coordinates real general\n1 1 1\n1 1 1\n");
    assert_message(&e, &f, 1, Some(23), "the banner's format word is `coordinates`; expected `coordinate` or `array`");
    let (e, f) = bad("object.mtx", "%%MatrixMarket vector coordinate real general\n1 1 1\n1 1 1\n");
    assert_message(&e, &f, 1, Some(16), "the banner's object word is `vector`; expected `matrix`");
    let (e, f) = bad("empty.mtx", "");
    assert_message(
        &e,
        &f,
        1,
        None,
        "the file is empty; expected the banner `%%MatrixMarket matrix coordinate real general`",
    );
}

#[test]
fn complex_pattern_hermitian_skew_are_refused_with_a_reason() {
    let (e, f) = bad("c.mtx", "%%MatrixMarket matrix coordinate complex general\n1 1 1\n1 1 1 0\n");
    assert!(matches!(e.kind(), ErrorKind::Unsupported { .. }));
    assert_message(
        &e,
        &f,
        1,
        Some(34),
        "`complex` matrices are not supported: FE mass, stiffness and damping matrices are real; export them with the `real` field",
    );
    let (e, _) = bad("p.mtx", "%%MatrixMarket matrix coordinate pattern general\n1 1 1\n1 1\n");
    assert!(e
        .to_string()
        .contains("`pattern` matrices are not supported: a pattern file holds positions without values"));
    let (e, _) = bad("h.mtx", "%%MatrixMarket matrix coordinate real hermitian\n1 1 1\n1 1 1\n");
    assert!(e
        .to_string()
        .contains("`hermitian` matrices are not supported: hermitian storage is for complex matrices"));
    let (e, f) = bad("s.mtx", "%%MatrixMarket matrix coordinate real skew-symmetric\n1 1 1\n1 1 1\n");
    assert_eq!((e.line(), e.column()), (Some(1), Some(39)));
    assert!(e.to_string().starts_with(&format!("{f}:1:39: `skew-symmetric` matrices are not supported")));
    let (e, f) = bad("field.mtx", "%%MatrixMarket matrix coordinate float general\n1 1 1\n1 1 1\n");
    assert_message(&e, &f, 1, Some(34), "the banner's field word is `float`; expected `real` or `integer`");
}

#[test]
fn bad_size_line() {
    let (e, f) = bad("size.mtx", "%%MatrixMarket matrix coordinate real general\n% c\n3 3\n");
    assert_message(
        &e,
        &f,
        3,
        None,
        "expected the size line `rows columns entries` (3 integers), found 2 field(s): `3 3`",
    );
    let (e, f) = bad("size2.mtx", "%%MatrixMarket matrix coordinate real general\n3 x 3\n");
    assert_message(&e, &f, 2, Some(3), "the number of columns must be a non-negative integer, found `x`");
    let (e, f) = bad("size3.mtx", "%%MatrixMarket matrix coordinate real general\n% only comments\n");
    assert_message(&e, &f, 3, None, "the file ends before the size line `rows columns entries`");
    let (e, f) = bad("size4.mtx", "%%MatrixMarket matrix coordinate real general\n0 0 0\n");
    assert_message(&e, &f, 2, None, "the matrix is declared 0 × 0; a matrix needs at least one row and one column");
    let (e, f) = bad("size5.mtx", "%%MatrixMarket matrix coordinate real general\n3 2 6\n");
    assert_message(&e, &f, 2, None, "the matrix is 3 × 2; FE matrices must be square");
}

#[test]
fn index_out_of_range_names_the_allowed_range() {
    let text = "%%MatrixMarket matrix coordinate real general\n3 3 3\n1 1 1\n2 4 1\n3 3 1\n";
    let (e, f) = bad("range.mtx", text);
    assert!(matches!(e.kind(), ErrorKind::IndexOutOfRange { index: 4, limit: 3, .. }));
    assert_message(
        &e,
        &f,
        4,
        Some(3),
        "column index 4 is out of range: the matrix has 3 columns, so it must lie in 1..=3",
    );
    let text = "%%MatrixMarket matrix coordinate real symmetric\n3 3 3\n1 1 1\n0 1 1\n3 3 1\n";
    let (e, f) = bad("zero.mtx", text);
    assert_message(&e, &f, 4, Some(1), "row index 0 is out of range: the matrix has 3 rows, so it must lie in 1..=3");
    let text = "%%MatrixMarket matrix coordinate real symmetric\n3 3 3\n1 1 1\n99999999999999999999 1 1\n3 3 1\n";
    let (e, f) = bad("huge.mtx", text);
    assert_message(&e, &f, 4, Some(1), "the row index `99999999999999999999` is too large (more than 64 bits)");
}

#[test]
fn duplicate_entries_name_both_lines() {
    let text = "%%MatrixMarket matrix coordinate real symmetric\n3 3 5\n1 1 1\n2 1 1\n% c\n2 2 1\n2 1 3\n3 3 1\n";
    let (e, f) = bad("dup.mtx", text);
    assert!(matches!(e.kind(), ErrorKind::Duplicate { row: 2, col: 1, first_line: 4 }));
    assert_message(
        &e,
        &f,
        7,
        None,
        "duplicate entry (2, 1): it was already given on line 4. Duplicates are refused because FE exports never repeat an entry: export the matrix again, assembled (one entry per position)",
    );
    // The same file with summing: (2,1) = 1 + 3.
    let opts = ReadOptions { duplicates: Duplicates::Sum, ..ReadOptions::default() };
    let m = read_ok("dup.mtx", text, &opts);
    assert_eq!(m.nnz(), 4);
    assert_eq!(m.to_dense()[3], 4.0);
}

#[test]
fn unsymmetric_data_declared_symmetric() {
    // An upper-triangle entry in symmetric storage: the data is not a lower triangle.
    let text = "%%MatrixMarket matrix coordinate real symmetric\n3 3 4\n1 1 1\n2 2 1\n1 3 0.5\n3 3 1\n";
    let (e, f) = bad("upper.mtx", text);
    assert!(matches!(e.kind(), ErrorKind::AboveDiagonal { row: 1, col: 3 }));
    assert_message(
        &e,
        &f,
        5,
        Some(3),
        "entry (1, 3) lies above the diagonal; symmetric storage holds the lower triangle only (row >= column). A file that stores the upper triangle must be transposed (swap its row and column fields); unsymmetric data needs `general` storage",
    );
}

#[test]
fn asymmetry_of_general_storage_reports_the_worst_pair() {
    let text =
        "%%MatrixMarket matrix coordinate real general\n3 3 7\n1 1 10\n2 1 1\n1 2 1.5\n2 2 10\n3 2 2\n2 3 4\n3 3 10\n";
    let (e, f) = bad("asym.mtx", text);
    assert_message(
        &e,
        &f,
        7,
        None,
        "the matrix is not symmetric: a(3, 2) = 2e0 (line 7) but a(2, 3) = 4e0 (line 8); |difference| = 2e0 exceeds the tolerance 1e-8 × max|a| = 1e-7. This is the worst pair: FE mass, stiffness and damping matrices are symmetric, so check the export (a wrong matrix, or rows and columns swapped in one block)",
    );
    // A partner that is not stored counts as 0.
    let text = "%%MatrixMarket matrix coordinate real general\n2 2 3\n1 1 1\n1 2 0.5\n2 2 1\n";
    let (e, f) = bad("missing.mtx", text);
    assert!(e.to_string().starts_with(&format!(
        "{f}:4: the matrix is not symmetric: a(2, 1) = 0e0 (not stored, i.e. 0) but a(1, 2) = 5e-1 (line 4)"
    )));
    // Without the check the file is fine.
    let opts = ReadOptions { symmetry_tolerance: None, ..ReadOptions::default() };
    assert_eq!(read_ok("missing.mtx", text, &opts).nnz(), 3);
}

#[test]
fn non_finite_values_are_refused() {
    for (tok, col) in [("NaN", 5), ("nan", 5), ("inf", 5), ("-Infinity", 5), ("1e400", 5)] {
        let text = format!("%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n1 1 1\n2 2 {tok}\n");
        let (e, f) = bad("nan.mtx", &text);
        assert_message(
            &e,
            &f,
            4,
            Some(col),
            &format!("the value `{tok}` is not finite; FE matrices and coordinates must hold finite numbers"),
        );
    }
}

#[test]
fn non_numeric_tokens_and_field_counts() {
    let (e, f) = bad("nn.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n1 1 1\n2 2 1,5\n");
    assert_message(&e, &f, 4, Some(5), "the value must be a real number, found `1,5`");
    let (e, f) = bad("nn2.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n1 1 1\n2.0 2 1\n");
    assert_message(&e, &f, 4, Some(1), "the row index must be a non-negative integer, found `2.0`");
    let (e, f) = bad("fc.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n1 1 1\n2 2 1 0\n");
    assert_message(&e, &f, 4, None, "expected 3 field(s) (row column value), found 4");
    let opts = ReadOptions { require_square: false, symmetry_tolerance: None, ..ReadOptions::default() };
    let (e, f) = bad_with("fa.mtx", "%%MatrixMarket matrix array real general\n2 1\n1\n2 3\n", &opts);
    assert_message(&e, &f, 4, None, "expected 1 field(s) (one value per line in array format), found 2");
}

#[test]
fn extra_entries_are_refused() {
    let (e, f) = bad("extra.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n1 1 1\n2 2 1\n\n2 1 1\n");
    assert_message(&e, &f, 6, None, "more entries than the 2 declared on line 2");
}

#[test]
fn size_mismatch_between_mass_and_stiffness_names_both_files() {
    let dir = common::tmp_dir("pair");
    let m = common::file(
        &dir,
        "housing_M.mtx",
        "%%MatrixMarket matrix coordinate real symmetric\n3 3 3\n1 1 1\n2 2 1\n3 3 1\n",
    );
    let k =
        common::file(&dir, "housing_K.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 2\n1 1 1\n2 2 1\n");
    let opts = ReadOptions::default();
    let (mm, kk) = (read_matrix_market_file(&m, &opts).unwrap(), read_matrix_market_file(&k, &opts).unwrap());
    let (ms, ks) = (m.display().to_string(), k.display().to_string());
    let e = validate_pair((&ms, &mm), (&ks, &kk), None).unwrap_err();
    assert_eq!(e.file(), ks);
    assert_eq!(e.line(), None);
    assert_eq!(
        e.to_string(),
        format!(
            "{ks}: the stiffness matrix is 2 × 2 but the mass matrix `{ms}` is 3 × 3; the matrices of one FE model must have equal sizes (exported from the same model with the same DOF numbering)"
        )
    );
    assert_eq!(validate_pair((&ms, &mm), (&ms, &mm), Some((&ms, &mm))).unwrap(), 3);
}

#[test]
fn declared_rows_out_of_proportion_are_refused() {
    let text = "%%MatrixMarket matrix coordinate real symmetric\n1000 1000 2\n1 1 1\n2 2 1\n";
    let (e, f) = bad("prop.mtx", text);
    assert_message(
        &e,
        &f,
        2,
        None,
        "the number of rows is 1000, but only 2 entries are declared: a square FE matrix has an entry on every diagonal position, so it needs at least as many entries as rows",
    );
    // Fine for a general sparse matrix.
    let opts = ReadOptions { require_square: false, ..ReadOptions::default() };
    assert_eq!(read_ok("prop.mtx", text, &opts).nrows, 1000);
}

#[test]
fn declared_dimension_1e12_is_refused_before_allocation() {
    let start = std::time::Instant::now();
    let text = "%%MatrixMarket matrix coordinate real general\n1000000000000 1000000000000 1000000000000\n1 1 1\n";
    let (e, f) = bad("huge.mtx", text);
    assert_message(
        &e,
        &f,
        2,
        None,
        "the number of rows is 1000000000000, more than the largest accepted dimension 2147483647",
    );
    // Entries out of proportion to the file: 10^12 declared in a 60-byte file.
    // Storage is not reserved for them; the reader reads what is there.
    let text = "%%MatrixMarket matrix coordinate real general\n10 10 1000000000000\n1 1 1\n";
    let (e, f) = bad_with("nnz.mtx", text, &ReadOptions::permissive());
    assert_message(&e, &f, 4, None, "the file ends after 1 of the 1000000000000 entries declared on line 2");
    // More entries than positions (without duplicates).
    let (e, f) = bad("pos.mtx", text);
    assert_message(
        &e,
        &f,
        2,
        None,
        "the number of entries is 1000000000000, more than the 100 positions of a 10 × 10 matrix can hold without duplicates",
    );
    // A dense array of 10^12 values.
    let (e, f) = bad("arr.mtx", "%%MatrixMarket matrix array real general\n1000000 1000000\n1\n");
    assert_message(&e, &f, 4, None, "the file ends after 1 of the 1000000000000 entries declared on line 2");
    // A stream has no length: the reader grows its storage instead and finds the truncation.
    let e = read_matrix_market(text.as_bytes(), "stream", &ReadOptions::permissive()).unwrap_err();
    assert_eq!(e.to_string(), "stream:4: the file ends after 1 of the 1000000000000 entries declared on line 2");
    // "Fast": these are header checks; a generous bound that only an attempt
    // to fill terabytes would break.
    assert!(start.elapsed().as_secs() < 10);
}

#[test]
fn missing_file_names_the_path() {
    let dir = common::tmp_dir("missing");
    let p: PathBuf = dir.join("nope.mtx");
    let e = read_matrix_market_file(&p, &ReadOptions::default()).unwrap_err();
    assert_eq!(e.file(), p.display().to_string());
    assert!(e.to_string().contains("open failed"), "{e}");
    let _ = Path::new("unused");
}
