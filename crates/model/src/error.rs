//! Model errors with file, key path, line and column, rendered like a compiler diagnostic.
//!
//! Every problem found in a model file — TOML syntax, serde shape errors (unknown key, wrong
//! type, missing key) and semantic validation — becomes one [`ModelError`]; loading returns all
//! of them at once as [`ModelErrors`], so that a user fixes a file in one pass instead of one
//! error per run (ripgrep-style "errors read like sentences", shared/STYLE.md).

use std::fmt;
use std::ops::Range;

/// One problem in a model file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelError {
    /// The file label (a path, or the label given to [`crate::Model::from_toml_str`]).
    pub file: String,
    /// Dotted key path with array indices, e.g. `shaft[0].section[1].outer_diameter`; empty for
    /// the document as a whole.
    pub key_path: String,
    /// 1-based line of the start of the offending text; `None` without source text
    /// ([`crate::Model::from_file`]).
    pub line: Option<usize>,
    /// 1-based column (in characters) of the start of the offending text.
    pub column: Option<usize>,
    /// 1-based column one past the end of the underlined text on the same line.
    pub end_column: Option<usize>,
    /// What is wrong, as a sentence fragment (`outer_diameter must be positive`).
    pub message: String,
    /// What would be accepted (`a positive length in m`); rendered as `expected ...`.
    pub expected: Option<String>,
    /// The source line that contains the error (without its line break).
    pub snippet: Option<String>,
}

impl ModelError {
    /// An error located by a byte span of `src` (when the source text is known).
    ///
    /// Out-of-range or non-UTF-8-boundary spans are clamped; this never panics.
    pub fn new(
        file: &str,
        key_path: impl Into<String>,
        src: Option<&str>,
        span: Option<Range<usize>>,
        message: impl Into<String>,
        expected: Option<String>,
    ) -> Self {
        let mut e = ModelError {
            file: file.to_string(),
            key_path: cut_words(&key_path.into()),
            line: None,
            column: None,
            end_column: None,
            message: cut_words(&message.into()),
            expected: expected.map(|x| cut_words(&x)),
            snippet: None,
        };
        if let (Some(src), Some(span)) = (src, span) {
            let loc = locate(src, span);
            e.line = Some(loc.line);
            e.column = Some(loc.column);
            e.end_column = Some(loc.end_column);
            e.snippet = Some(loc.snippet);
        }
        e
    }

    /// An error about the file as a whole (I/O, for instance): no key path, no location.
    pub fn whole_file(file: &str, message: impl Into<String>) -> Self {
        ModelError::new(file, "", None, None, message, None)
    }
}

/// Longest word (run without whitespace) that a message repeats from the file; a longer one
/// (a megabyte-long string value or key echoed by the TOML parser) keeps its start and end.
pub const WORD_WIDTH: usize = 64;

/// `text` with every word longer than [`WORD_WIDTH`] characters cut to its first 40 and last
/// 12 characters around `…`, so that a report stays readable whatever the file holds.
fn cut_words(text: &str) -> String {
    if text.len() <= WORD_WIDTH {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len().min(4 * WORD_WIDTH));
    let mut word: Vec<char> = Vec::new();
    let flush = |word: &mut Vec<char>, out: &mut String| {
        if word.len() > WORD_WIDTH {
            out.extend(&word[..40]);
            out.push('…');
            out.extend(&word[word.len() - 12..]);
        } else {
            out.extend(word.iter());
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_whitespace() {
            flush(&mut word, &mut out);
            out.push(c);
        } else {
            word.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}

/// Line/column location of a span.
struct Location {
    line: usize,
    column: usize,
    end_column: usize,
    snippet: String,
}

/// Largest char boundary `<= i` (clamped to the string length).
fn floor_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Converts a byte span into a 1-based line and column (columns counted in characters, which
/// is what editors show for UTF-8 files).
fn locate(src: &str, span: Range<usize>) -> Location {
    let start = floor_boundary(src, span.start);
    let end = floor_boundary(src, span.end.max(start));
    let before = src.get(..start).unwrap_or("");
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = before.matches('\n').count() + 1;
    let rest = src.get(line_start..).unwrap_or("");
    let line_len = rest.find('\n').unwrap_or(rest.len());
    let line_text = rest.get(..line_len).unwrap_or("");
    let column = src.get(line_start..start).map_or(0, |s| s.chars().count()) + 1;
    let line_end = line_start + line_len;
    let clipped_end = end.min(line_end);
    let width = src.get(start..clipped_end.max(start)).map_or(0, |s| s.trim_end_matches('\r').chars().count());
    Location {
        line,
        column,
        end_column: column + width.max(1),
        snippet: line_text.trim_end_matches('\r').replace('\t', " "),
    }
}

impl fmt::Display for ModelError {
    /// Renders a compiler-style report:
    ///
    /// ```text
    /// error: outer_diameter must be positive
    ///   --> examples/rotor.toml:12:18 (shaft[0].section[1].outer_diameter)
    ///    |
    /// 12 | outer_diameter = -0.05
    ///    |                  ^^^^^ expected a positive length in m
    /// ```
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.render(f, "error")
    }
}

/// Longest source line echoed in a report, in characters; a longer line is cut around the
/// underlined text and the cut is marked with `…`.
pub const SNIPPET_WIDTH: usize = 80;

/// The part of `line` shown in a report and the 1-based column of `col` in it: the whole line
/// when it is at most [`SNIPPET_WIDTH`] characters, otherwise a window of that width that starts
/// 20 characters before the column (so the underline stays in view), with `…` at each cut.
fn window(line: &str, col: usize) -> (String, usize) {
    let chars: Vec<char> = line.chars().collect();
    if chars.len() <= SNIPPET_WIDTH {
        return (line.to_string(), col);
    }
    let start = col.saturating_sub(21).min(chars.len().saturating_sub(SNIPPET_WIDTH));
    let end = (start + SNIPPET_WIDTH).min(chars.len());
    let mut shown = String::new();
    let mut col = col - start;
    if start > 0 {
        shown.push('…');
        col += 1;
    }
    shown.extend(chars.get(start..end).unwrap_or(&[]));
    if end < chars.len() {
        shown.push('…');
    }
    (shown, col)
}

impl ModelError {
    /// Renders the report with `label` (`error`, `warning`) before the message.
    fn render(&self, f: &mut fmt::Formatter<'_>, label: &str) -> fmt::Result {
        writeln!(f, "{label}: {}", self.message)?;
        let gutter = self.line.map_or(1, |l| l.to_string().len());
        let pad = " ".repeat(gutter);
        write!(f, "{pad}--> {}", self.file)?;
        if let (Some(line), Some(col)) = (self.line, self.column) {
            write!(f, ":{line}:{col}")?;
        }
        if !self.key_path.is_empty() {
            write!(f, " ({})", self.key_path)?;
        }
        match (&self.snippet, self.line, self.column) {
            (Some(snippet), Some(line), Some(col)) => {
                let (shown, shown_col) = window(snippet, col);
                let room = shown.chars().count().saturating_sub(shown_col.saturating_sub(1)).max(1);
                writeln!(f)?;
                writeln!(f, "{pad} |")?;
                writeln!(f, "{line} | {shown}")?;
                let width = self.end_column.map_or(1, |e| e.saturating_sub(col).clamp(1, room));
                write!(f, "{pad} | {}{}", " ".repeat(shown_col.saturating_sub(1)), "^".repeat(width))?;
                if let Some(expected) = &self.expected {
                    write!(f, " expected {expected}")?;
                }
            }
            _ => {
                if let Some(expected) = &self.expected {
                    writeln!(f)?;
                    write!(f, "{pad} = expected {expected}")?;
                }
            }
        }
        Ok(())
    }
}

/// Something in a model file that is accepted but implausible (docs/model-reference.md,
/// "Plausibility"), located like an error and rendered as `warning: ...`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelWarning(pub ModelError);

impl fmt::Display for ModelWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.render(f, "warning")
    }
}

/// A number exactly as given, readable in a message: the shortest text that reads back as `x`
/// (so a value just past a bound is shown as it is), in exponent form outside [1e-4, 1e6)
/// (`1e308`, not the 309 digits of `{}`).
pub fn exact(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A number in short form for messages: the shortest text that reads back as `x` rounded to 6
/// significant digits, in plain notation for magnitudes in [1e-4, 1e6) and as `1.5e-7` or
/// `1e308` otherwise (never the 309 digits of `{}` for 1e308).
pub fn short(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let sci = format!("{x:.5e}");
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let mantissa = if mantissa.contains('.') { mantissa.trim_end_matches('0').trim_end_matches('.') } else { mantissa };
    if (-4..6).contains(&exponent) {
        let rounded: f64 = format!("{mantissa}e{exponent}").parse().unwrap_or(x);
        format!("{rounded}")
    } else {
        format!("{mantissa}e{exponent}")
    }
}

impl std::error::Error for ModelError {}

/// All the problems found in one model file (never empty when returned as an error).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", render_all(.0))]
pub struct ModelErrors(pub Vec<ModelError>);

impl ModelErrors {
    /// The errors, in file order (errors without a line come last).
    pub fn iter(&self) -> std::slice::Iter<'_, ModelError> {
        self.0.iter()
    }

    /// Number of errors.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when there is no error (never the case for a returned `Err`).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Sorts by line and column, stable (so errors on one line keep their discovery order).
    pub(crate) fn sorted(mut errors: Vec<ModelError>) -> Self {
        errors.sort_by_key(|e| (e.line.unwrap_or(usize::MAX), e.column.unwrap_or(0)));
        errors.dedup();
        ModelErrors(errors)
    }
}

impl<'a> IntoIterator for &'a ModelErrors {
    type Item = &'a ModelError;
    type IntoIter = std::slice::Iter<'a, ModelError>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

fn render_all(errors: &[ModelError]) -> String {
    let mut out = String::new();
    for (i, e) in errors.iter().enumerate() {
        if i > 0 {
            out.push_str("\n\n");
        }
        out.push_str(&e.to_string());
    }
    if errors.len() > 1 {
        let file = errors.first().map_or("", |e| e.file.as_str());
        out.push_str(&format!("\n\nerror: could not load model `{file}` due to {} errors", errors.len()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_numbers_are_the_given_value_without_hundreds_of_digits() {
        assert_eq!(exact(1e308), "1e308");
        assert_eq!(exact(-2.5e-300), "-2.5e-300");
        assert_eq!(exact(1.0000001), "1.0000001");
        assert_eq!(exact(0.0012), "0.0012");
        assert_eq!(exact(123456.0), "123456");
        assert_eq!(exact(1234567.0), "1.234567e6");
        assert_eq!(exact(0.0), "0");
        for x in [1e308, 3.3e-7, 0.1 + 0.2, 7e5, -9.87654321e12] {
            assert_eq!(exact(x).parse::<f64>().unwrap(), x);
        }
    }

    fn error_at(src: &str, span: Range<usize>) -> ModelError {
        ModelError::new("f.toml", "a.b", Some(src), Some(span), "bad", Some("good".into()))
    }

    #[test]
    fn lines_and_columns_are_one_based_and_count_characters() {
        let src = "x = 1\nnamé = \"é\" # z\n";
        let start = src.find("\"é\"").unwrap();
        let e = error_at(src, start..start + "\"é\"".len());
        assert_eq!((e.line, e.column, e.end_column), (Some(2), Some(8), Some(11)));
        assert_eq!(e.snippet.as_deref(), Some("namé = \"é\" # z"));
    }

    #[test]
    fn crlf_and_out_of_range_spans_do_not_panic() {
        let src = "a = 1\r\nb = 2\r\n";
        let e = error_at(src, 11..12);
        assert_eq!((e.line, e.column), (Some(2), Some(5)));
        assert_eq!(e.snippet.as_deref(), Some("b = 2"));
        let e = error_at(src, 500..900);
        assert_eq!(e.line, Some(3));
        let e = error_at("é", 1..2); // inside a character
        assert_eq!(e.column, Some(1));
        let e = error_at("", 0..0);
        assert_eq!((e.line, e.column, e.end_column), (Some(1), Some(1), Some(2)));
    }

    #[test]
    fn a_multi_line_span_is_underlined_to_the_end_of_its_first_line() {
        let src = "v = [\n1,\n2]\n";
        let e = error_at(src, 4..src.len() - 1);
        assert_eq!((e.column, e.end_column), (Some(5), Some(6)));
    }

    #[test]
    fn the_gutter_grows_with_the_line_number() {
        let src = format!("{}x = -1\n", "\n".repeat(99));
        let e = error_at(&src, 103..105);
        let text = e.to_string();
        assert_eq!(text, "error: bad\n   --> f.toml:100:5 (a.b)\n    |\n100 | x = -1\n    |     ^^ expected good");
    }

    #[test]
    fn numbers_print_short() {
        assert_eq!(short(1e308), "1e308");
        assert_eq!(short(-1e-300), "-1e-300");
        assert_eq!(short(0.035), "0.035");
        assert_eq!(short(2.1e11), "2.1e11");
        assert_eq!(short(1.0 / 3.0), "0.333333");
        assert_eq!(short(7850.0), "7850");
        assert_eq!(short(123456789.0), "1.23457e8");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn long_lines_are_cut_around_the_underline() {
        let src = format!("x = [{}9, {}1]\n", "1, ".repeat(100), "1, ".repeat(100));
        let at = src.find('9').unwrap();
        let text = error_at(&src, at..at + 1).to_string();
        let echoed = text.lines().nth(3).unwrap();
        let caret = text.lines().nth(4).unwrap();
        // `1 | ` + `…` + 80 characters + `…`
        assert_eq!(echoed.chars().count(), 4 + SNIPPET_WIDTH + 2, "{text}");
        assert!(echoed.starts_with("1 | …") && echoed.ends_with('…'), "{text}");
        // The caret still points at the `9`.
        let col = caret.find('^').unwrap();
        assert_eq!(echoed.chars().nth(caret[..col].chars().count()), Some('9'), "{text}");
        // Short lines are echoed whole.
        let e = error_at("x = -1", 4..6);
        assert!(e.to_string().contains("1 | x = -1\n"));
    }

    #[test]
    fn a_megabyte_line_is_echoed_as_a_window_and_long_words_are_cut() {
        // A 1 MB string value where a number belongs, as the parser reports it: the message
        // repeats the value, the snippet is the whole line.
        let value = "a".repeat(1_000_000);
        let src = format!("x = 1\ndensity = \"{value}\" # kg/m^3\n");
        let at = src.find('"').unwrap();
        let message = format!("invalid type: string \"{value}\", expected a number");
        let e =
            ModelError::new("f.toml", "material[0].density", Some(&src), Some(at..at + value.len() + 2), message, None);
        let text = e.to_string();
        // Lines of a few dozen characters, not a megabyte: message, snippet and caret row.
        assert!(text.lines().all(|l| l.chars().count() <= 120), "{}", &text[..300.min(text.len())]);
        assert!(text.starts_with("error: invalid type: string \"aaaa"), "{text}");
        assert!(text.contains("aaaa…aaaa") && text.contains("expected a number"), "{text}");
        assert_eq!(e.line, Some(2));
        // The caret row starts under the opening quote and stays within the echoed window.
        let echoed = text.lines().nth(3).unwrap();
        let caret = text.lines().nth(4).unwrap();
        let col = caret.find('^').unwrap();
        assert_eq!(echoed.chars().nth(caret[..col].chars().count()), Some('"'), "{text}");
        // Ordinary messages are left as they are.
        assert_eq!(cut_words("outer_diameter must be positive"), "outer_diameter must be positive");
        let long_key = "k".repeat(200);
        assert_eq!(cut_words(&format!("unknown field `{long_key}`")).chars().count(), "unknown field ".len() + 53);
    }

    #[test]
    fn several_errors_end_with_a_summary() {
        let e = error_at("x = 1", 4..5);
        let all = ModelErrors(vec![e.clone(), e]);
        assert!(all.to_string().ends_with("error: could not load model `f.toml` due to 2 errors"));
    }
}
