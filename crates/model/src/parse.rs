//! TOML text → [`ModelFile`], with every syntax and shape error located.
//!
//! toml's own errors carry a byte span but no key path, and `toml::from_str` stops at the first
//! error. This module therefore
//! 1. parses the document with [`DeTable::parse_recoverable`] (all syntax errors at once),
//! 2. deserialises the whole [`ModelFile`] from the parsed table, and, if that fails,
//! 3. deserialises each top-level entry and each element of each array of tables on its own, so
//!    that independent shape errors (an unknown key in `shaft[0]` and a wrong type in `mesh[1]`)
//!    are all reported;
//! 4. computes each error's key path by walking the parsed document for the innermost key or
//!    value whose span contains the error span.

use std::ops::Range;

use serde::de::{DeserializeOwned, Error as _};
use serde::Deserialize;
use toml::de::{DeTable, DeValue, ValueDeserializer};
use toml::Spanned;

use crate::error::ModelError;
use crate::file::*;

/// A toml error reduced to what we use of it.
struct RawError {
    message: String,
    span: Option<Range<usize>>,
}

impl From<toml::de::Error> for RawError {
    fn from(e: toml::de::Error) -> Self {
        RawError { message: e.message().to_string(), span: e.span() }
    }
}

/// The most syntax errors reported one by one; toml's recovery can find one per token of a
/// broken line, each carrying its key path, so a 24 kB file once gave 2 062 of them (7 MB of
/// messages, 82 MB peak heap).
const MAX_SYNTAX_ERRORS: usize = 50;

/// Parses `src` into a [`ModelFile`], or returns every error found (syntax first; at most
/// [`MAX_SYNTAX_ERRORS`] of them, then a count of the rest).
pub(crate) fn parse_model_file(src: &str, file: &str) -> Result<ModelFile, Vec<ModelError>> {
    let (doc, syntax_errors) = DeTable::parse_recoverable(src);
    if !syntax_errors.is_empty() {
        let n = syntax_errors.len();
        let mut errors: Vec<ModelError> =
            syntax_errors.into_iter().take(MAX_SYNTAX_ERRORS).map(|e| convert(e.into(), src, file, &doc)).collect();
        if n > MAX_SYNTAX_ERRORS {
            errors.push(ModelError::whole_file(
                file,
                format!(
                    "{} more syntax errors not shown (the first {MAX_SYNTAX_ERRORS} are listed)",
                    n - MAX_SYNTAX_ERRORS
                ),
            ));
        }
        return Err(errors);
    }
    match ModelFile::deserialize(toml::de::Deserializer::from(doc.clone())) {
        Ok(model) => Ok(model),
        Err(first) => {
            let mut raw = Vec::new();
            collect_piecewise(&doc, &mut raw);
            if raw.is_empty() {
                raw.push(first.into());
            }
            Err(raw.into_iter().map(|e| convert(e, src, file, &doc)).collect())
        }
    }
}

/// Deserialises the top-level entries one by one (mirrors [`ModelFile`]'s fields; the test
/// `piecewise_parse_agrees_with_whole_parse` keeps the two in step).
fn collect_piecewise(doc: &Spanned<DeTable<'_>>, sink: &mut Vec<RawError>) {
    let table = doc.get_ref();
    for (key, value) in table.iter() {
        match key.get_ref().as_ref() {
            "name" | "description" => check::<Str>(value, sink),
            "material" => check_items::<MaterialDef>(value, sink),
            "shaft" => check_items::<ShaftDef>(value, sink),
            "body" => check_items::<BodyDef>(value, sink),
            "spring" => check_items::<SpringDef>(value, sink),
            "mass" => check_items::<MassDef>(value, sink),
            "bearing" => check_items::<BearingDef>(value, sink),
            "mesh" => check_items::<MeshDef>(value, sink),
            "coupling" => check_items::<CouplingDef>(value, sink),
            "excitation" => check_items::<ExcitationDef>(value, sink),
            "unbalance" => check_items::<UnbalanceDef>(value, sink),
            "housing" => check::<HousingDef>(value, sink),
            "operating" => check::<OperatingDef>(value, sink),
            "analysis" => check::<AnalysisDef>(value, sink),
            other => sink.push(RawError {
                // serde's own wording, identical to what the derived impl would say.
                message: toml::de::Error::unknown_field(other, MODEL_FILE_FIELDS).message().to_string(),
                span: Some(key.span()),
            }),
        }
    }
    if !table.contains_key("name") {
        sink.push(RawError { message: toml::de::Error::missing_field("name").message().to_string(), span: Some(0..0) });
    }
}

fn check<T: DeserializeOwned>(value: &Spanned<DeValue<'_>>, sink: &mut Vec<RawError>) {
    if let Err(e) = T::deserialize(ValueDeserializer::from(value.clone())) {
        sink.push(e.into());
    }
}

fn check_items<T: DeserializeOwned>(value: &Spanned<DeValue<'_>>, sink: &mut Vec<RawError>) {
    match value.get_ref() {
        DeValue::Array(items) => {
            for item in items.iter() {
                check::<T>(item, sink);
            }
        }
        _ => check::<Vec<T>>(value, sink),
    }
}

/// Converts a toml error (syntax or serde) into a located [`ModelError`].
fn convert(e: RawError, src: &str, file: &str, doc: &Spanned<DeTable<'_>>) -> ModelError {
    let mut key_path = e.span.as_ref().map(|s| key_path_at(doc, s)).unwrap_or_default();
    let mut message = friendly_message(&e.message);
    if message == "duplicate key" {
        // toml names neither the key nor its table: take the key from the source text and the
        // table from the nearest entry before it (the first definition is in the same table).
        if let Some(key) = e.span.as_ref().and_then(|s| src.get(s.clone())) {
            let key = key.trim().to_string();
            message = format!("duplicate key `{key}`");
            if key_path.is_empty() {
                let parent = e.span.as_ref().map(|s| parent_path_before(doc, s.start)).unwrap_or_default();
                key_path = if key.contains('.') || key.contains('"') || key.contains('\'') {
                    if parent.is_empty() {
                        key
                    } else {
                        format!("{parent}.{key}")
                    }
                } else {
                    join_key(&parent, &key)
                };
            }
        }
    }
    if let Some(missing) = backticked_after(&message, "missing field ") {
        key_path = join_key(&key_path, &missing);
    }
    ModelError::new(file, key_path, Some(src), e.span, message, None)
}

/// Rewrites serde's Rust-centric type names into the words of the schema.
fn friendly_message(message: &str) -> String {
    let mut m = message.trim().to_string();
    for (from, to) in [
        ("expected f64", "expected a number"),
        ("expected i64", "expected an integer"),
        ("expected u64", "expected a non-negative integer"),
        ("expected a sequence", "expected an array"),
        ("expected a boolean", "expected `true` or `false`"),
    ] {
        m = m.replace(from, to);
    }
    if let Some(pos) = m.find("expected struct ") {
        m.truncate(pos);
        m.push_str("expected a table");
    }
    m
}

/// The text between the first pair of backticks after `prefix`, if `message` starts with it.
fn backticked_after(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?;
    let rest = rest.strip_prefix('`')?;
    let end = rest.find('`')?;
    rest.get(..end).map(str::to_string)
}

/// Appends `key` to a dotted key path.
pub(crate) fn join_key(path: &str, key: &str) -> String {
    let key = quote_key(key);
    if path.is_empty() {
        key
    } else {
        format!("{path}.{key}")
    }
}

/// Bare keys as they are; anything else quoted, as TOML would need it.
fn quote_key(key: &str) -> String {
    if !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        key.to_string()
    } else {
        format!("{key:?}")
    }
}

#[derive(Clone)]
enum Segment {
    Key(String),
    Index(usize),
}

fn render_path(segments: &[Segment]) -> String {
    let mut out = String::new();
    for s in segments {
        match s {
            Segment::Key(k) => out = join_key(&out, k),
            Segment::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// Whether span `outer` contains span `inner` (an empty `inner` is contained when its position
/// lies inside `outer`; an empty `outer`, like the document's own `0..0`, contains nothing).
fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    if outer.is_empty() {
        return false;
    }
    if inner.is_empty() {
        return outer.start <= inner.start && inner.start < outer.end;
    }
    outer.start <= inner.start && inner.end <= outer.end
}

/// The key path of the innermost key or value whose span contains `target`.
///
/// Standard table headers (`[a.b]`, `[[shaft]]`) span only the header, not the body, so the walk
/// cannot prune by containment; it visits the whole tree (model files are small) and keeps the
/// deepest match.
pub(crate) fn key_path_at(doc: &Spanned<DeTable<'_>>, target: &Range<usize>) -> String {
    let mut best: Option<Vec<Segment>> = None;
    let mut path = Vec::new();
    walk_table(doc.get_ref(), target, &mut path, &mut best);
    best.map(|p| render_path(&p)).unwrap_or_default()
}

/// The table path of the last entry that ends at or before `pos` (best effort, for errors the
/// parsed document does not contain, such as a duplicate key).
fn parent_path_before(doc: &Spanned<DeTable<'_>>, pos: usize) -> String {
    fn walk(table: &DeTable<'_>, pos: usize, path: &mut Vec<Segment>, best: &mut Option<(usize, Vec<Segment>)>) {
        for (key, value) in table.iter() {
            let end = value.span().end;
            if end <= pos && best.as_ref().is_none_or(|(e, _)| end >= *e) {
                *best = Some((end, path.clone()));
            }
            path.push(Segment::Key(key.get_ref().to_string()));
            match value.get_ref() {
                DeValue::Table(t) => walk(t, pos, path, best),
                DeValue::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        if let DeValue::Table(t) = item.get_ref() {
                            path.push(Segment::Index(i));
                            walk(t, pos, path, best);
                            path.pop();
                        }
                    }
                }
                _ => {}
            }
            path.pop();
        }
    }
    let mut best = None;
    walk(doc.get_ref(), pos, &mut Vec::new(), &mut best);
    best.map(|(_, p)| render_path(&p)).unwrap_or_default()
}

fn consider(path: &[Segment], best: &mut Option<Vec<Segment>>) {
    if best.as_ref().is_none_or(|b| path.len() >= b.len()) {
        *best = Some(path.to_vec());
    }
}

fn walk_table(table: &DeTable<'_>, target: &Range<usize>, path: &mut Vec<Segment>, best: &mut Option<Vec<Segment>>) {
    for (key, value) in table.iter() {
        path.push(Segment::Key(key.get_ref().to_string()));
        if contains(&key.span(), target) {
            consider(path, best);
        }
        walk_value(value, target, path, best);
        path.pop();
    }
}

fn walk_value(
    value: &Spanned<DeValue<'_>>,
    target: &Range<usize>,
    path: &mut Vec<Segment>,
    best: &mut Option<Vec<Segment>>,
) {
    if contains(&value.span(), target) {
        consider(path, best);
    }
    match value.get_ref() {
        DeValue::Table(t) => walk_table(t, target, path, best),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                path.push(Segment::Index(i));
                walk_value(item, target, path, best);
                path.pop();
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path_of(src: &str, needle: &str) -> String {
        let doc = DeTable::parse(src).unwrap();
        let start = src.find(needle).unwrap();
        key_path_at(&doc, &(start..start + needle.len()))
    }

    #[test]
    fn key_paths_track_tables_arrays_and_inline_tables() {
        let src = "name = 'x'\n[[shaft]]\nname = 'a'\n[[shaft]]\nname = 'b'\n[[shaft.section]]\nfrom = 0\n[[shaft.section]]\nfrom = 11\n[op]\nt = { u = [1, 2, 33] }\n";
        assert_eq!(path_of(src, "'b'"), "shaft[1].name");
        assert_eq!(path_of(src, "11"), "shaft[1].section[1].from");
        assert_eq!(path_of(src, "33"), "op.t.u[2]");
        assert_eq!(path_of(src, "[op]"), "op");
        assert_eq!(path_of(src, "name = 'x'"), "");
        assert_eq!(path_of(src, "name"), "name");
    }

    #[test]
    fn odd_keys_are_quoted_in_key_paths() {
        assert_eq!(join_key("a", "b c"), "a.\"b c\"");
        assert_eq!(join_key("", "ok_key-1"), "ok_key-1");
    }

    #[test]
    fn serde_type_names_become_schema_words() {
        assert_eq!(
            friendly_message("invalid type: string \"x\", expected f64"),
            "invalid type: string \"x\", expected a number"
        );
        assert_eq!(
            friendly_message("invalid type: integer `3`, expected struct HousingDef"),
            "invalid type: integer `3`, expected a table"
        );
    }

    /// The piecewise collector mirrors `ModelFile`: on the complete example it finds nothing,
    /// and on each bad shape it finds what the whole-file parse finds first.
    #[test]
    fn piecewise_parse_agrees_with_whole_parse() {
        let src = include_str!("../tests/data/two_shafts.toml");
        let doc = DeTable::parse(src).unwrap();
        let mut raw = Vec::new();
        collect_piecewise(&doc, &mut raw);
        assert!(raw.is_empty(), "{:?}", raw.iter().map(|e| &e.message).collect::<Vec<_>>());

        for (from, to) in [
            ("teeth = 23", "teeth = 2.5"),
            ("kind = \"rolling\"", "kind = \"sliding\""),
            ("modes = 100", "modes = \"many\""),
            ("spin = 1", "spin = 1\nturbo = true"),
            ("description", "descriptio"),
        ] {
            let bad = src.replacen(from, to, 1);
            let whole =
                ModelFile::deserialize(toml::de::Deserializer::from(DeTable::parse(&bad).unwrap())).unwrap_err();
            let doc = DeTable::parse(&bad).unwrap();
            let mut raw = Vec::new();
            collect_piecewise(&doc, &mut raw);
            assert!(
                raw.iter().any(|e| e.message == whole.message() && e.span == whole.span()),
                "{from}: whole {:?} {:?}, piecewise {:?}",
                whole.message(),
                whole.span(),
                raw.iter().map(|e| (&e.message, &e.span)).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn all_syntax_errors_are_reported_at_once() {
        let src = "name = 'x'\na = \nb = 1\nc = [1,\n";
        let errors = parse_model_file(src, "f.toml").unwrap_err();
        assert!(!errors.is_empty());
        assert!(errors.iter().all(|e| e.line.is_some()));
    }
}
