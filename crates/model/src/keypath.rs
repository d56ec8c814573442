//! Key paths: one numeric key of a model file named by a dotted path, for sweeps
//! (`--param mesh.G1.single_pair_stiffness`) and `--set PATH=VALUE`.
//!
//! ## Path syntax (`docs/model-reference.md`, "Key paths")
//!
//! Segments are separated by `.` and follow the file's own table names:
//!
//! - a key of a table: `operating.speed_rpm`, `housing.generated.wall_thickness`,
//!   `shaft.driving.damping.modal_ratio` (inline tables are tables);
//! - an element of an array of tables **by its `name`** where the table has a `name` key
//!   (`mesh.G1.backlash`, `bearing.B1.clearance`, `shaft.driving.gear.G1-pinion.teeth`,
//!   `housing.seat.B1.ring.radius`); where the name is optional (`shaft.disc`, `spring`, `mass`)
//!   an element without a name is addressed by its **0-based** index in that array, and a name
//!   wins over an index if both read the same;
//! - an element of an array of tables without a `name` key (`shaft.section`, `housing.support`)
//!   by its 0-based index: `shaft.driving.section.1.outer_diameter`;
//! - an element of an array of numbers by its 0-based index: `shaft.driving.nodes.3`,
//!   `mesh.G1.transmission_error.amplitudes.0`.
//!
//! A segment made of anything but ASCII letters, digits, `_` and `-` is written in double quotes,
//! with `\"` and `\\` as the only escapes: `material."steel 1.4301".density`.
//!
//! The schema below mirrors the serde types of [`crate::file`] (the test
//! `schema_mirrors_the_file_types` keeps the two in step): it knows which keys are numbers, which
//! are integers, and which optional keys may be created.

use toml::{Table, Value};

/// Why a key path or an assignment could not be used. Every variant names the path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyPathError {
    /// The path is not well formed.
    #[error("`{path}` is not a key path: {reason}")]
    Syntax {
        /// The path as given.
        path: String,
        /// What is wrong with it.
        reason: String,
    },
    /// `PATH=VALUE` could not be split or its value is not a number.
    #[error("`{text}` is not PATH=VALUE: {reason}")]
    Assignment {
        /// The assignment as given.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The model text is not TOML.
    #[error("the model is not valid TOML: {0}")]
    Toml(String),
    /// The first segment names no table of a model file.
    #[error("`{path}`: a model file has no table `{table}`; the tables with numeric keys are {}", list(.valid))]
    UnknownTable {
        /// The path as given.
        path: String,
        /// The first segment.
        table: String,
        /// The top-level tables that hold numeric keys.
        valid: Vec<String>,
    },
    /// No element of an array of tables has this name (or index).
    #[error("`{path}`: `{array}` has no element `{selector}`; {}", existing_elements(.existing))]
    UnknownElement {
        /// The path as given.
        path: String,
        /// The array of tables (a path prefix, `mesh` or `shaft.driving.section`).
        array: String,
        /// The name or index asked for.
        selector: String,
        /// The names (or indices) of the elements that exist.
        existing: Vec<String>,
    },
    /// The table has no such key (or none that is numeric).
    #[error("`{path}`: `{table}` has no key `{key}`; its numeric keys are {}", list(.valid))]
    UnknownKey {
        /// The path as given.
        path: String,
        /// The table (a path prefix).
        table: String,
        /// The key asked for.
        key: String,
        /// The numeric keys of that table, relative to it.
        valid: Vec<String>,
    },
    /// The key exists but holds no number.
    #[error("`{path}` is not a numeric key: it is {what}")]
    NotNumeric {
        /// The path as given.
        path: String,
        /// What the key holds (`a gear name`).
        what: String,
    },
    /// The path stops at a table or an array.
    #[error("`{path}` is {what}, not a number; {}", continue_with(.next))]
    Incomplete {
        /// The path as given.
        path: String,
        /// What the path stops at (`a table`).
        what: String,
        /// The segments that may follow.
        next: Vec<String>,
    },
    /// The path goes on past a number.
    #[error("`{path}`: `{number}` is a number; nothing lies below it")]
    PastNumber {
        /// The path as given.
        path: String,
        /// The prefix of the path that is a number.
        number: String,
    },
    /// An index into an array of numbers is not an index or too large.
    #[error("`{path}`: `{array}` has {len} values, indexed 0 to {}; `{index}` is none of them", .len.saturating_sub(1))]
    BadIndex {
        /// The path as given.
        path: String,
        /// The array (a path prefix).
        array: String,
        /// The segment used as index.
        index: String,
        /// Length of the array.
        len: usize,
    },
    /// The key belongs to a table of another kind (a linear bearing's key on a rolling bearing).
    #[error("`{path}`: `{key}` is not a key of a table with {selector} = \"{variant}\"; its numeric keys are {}", list(.valid))]
    OtherVariant {
        /// The path as given.
        path: String,
        /// The key asked for.
        key: String,
        /// The key that selects the kind (`kind`).
        selector: String,
        /// Its value in this table (`rolling`).
        variant: String,
        /// The numeric keys of that table, relative to it.
        valid: Vec<String>,
    },
    /// An array of numbers that is absent cannot be created by a key path.
    #[error("`{path}`: `{array}` is absent from the model; a key path sets one value, it does not create arrays (write `{array}` into the model file)")]
    AbsentArray {
        /// The path as given.
        path: String,
        /// The absent array (a path prefix).
        array: String,
    },
    /// The model text holds something other than the schema says at this path.
    #[error("`{path}`: `{at}` is {found} in the model, where the model format has {expected}")]
    Shape {
        /// The path as given.
        path: String,
        /// The prefix of the path where the text differs.
        at: String,
        /// The TOML type found.
        found: String,
        /// What the format expects.
        expected: String,
    },
    /// The edited value tree could not be written back as TOML (not expected to happen: the
    /// result is checked rather than trusted).
    #[error("`{path}`: the model could not be rewritten: {reason}")]
    Rewrite {
        /// The path as given.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The value is NaN or infinite.
    #[error("`{path}`: {value} is not a finite number")]
    NonFinite {
        /// The path as given.
        path: String,
        /// The value.
        value: f64,
    },
    /// An integer key was given a value that is not an integer of its range.
    #[error("`{path}` is an integer key: {value} is not {expected}")]
    NotInteger {
        /// The path as given.
        path: String,
        /// The value.
        value: f64,
        /// What the key accepts (`a non-negative integer`).
        expected: String,
    },
}

fn list(items: &[String]) -> String {
    if items.is_empty() {
        return "none".to_string();
    }
    items.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", ")
}

fn continue_with(next: &[String]) -> String {
    if next.is_empty() {
        "the model has nothing below it".to_string()
    } else {
        format!("continue the path with one of {}", list(next))
    }
}

fn existing_elements(items: &[String]) -> String {
    if items.is_empty() {
        "the model has no such element".to_string()
    } else {
        format!("the elements are {}", list(items))
    }
}

// ---------------------------------------------------------------------------------------------
// The schema: a mirror of crate::file, kept in step by `schema_mirrors_the_file_types`.

/// What a key of a model file holds.
#[derive(Clone, Copy)]
enum Field {
    /// A number (written as a float; an integer in the file is accepted too).
    Float,
    /// A non-negative integer (counts, node indices).
    Count,
    /// An integer of either sign.
    Signed,
    /// An array of numbers, its elements addressed by 0-based index.
    Numbers,
    /// Not a number: what it is, for messages.
    Text(&'static str),
    /// A table (standard or inline).
    Table(&'static Schema),
    /// An array of tables and how its elements are addressed.
    Tables(&'static Schema, Select),
}

/// How the elements of an array of tables are addressed.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Select {
    /// By `name`; an element without a name by its 0-based index.
    Name,
    /// By 0-based index (the table has no `name` key).
    Index,
}

/// The keys of one table, in the order of its serde type.
struct Schema {
    fields: &'static [(&'static str, Field)],
    /// Keys that exist only for one value of a selector key (the bearing `kind`).
    variants: Option<Variants>,
}

struct Variants {
    selector: &'static str,
    cases: &'static [(&'static str, &'static [&'static str])],
}

impl Schema {
    fn field(&self, key: &str) -> Option<Field> {
        self.fields.iter().find(|(k, _)| *k == key).map(|&(_, f)| f)
    }

    /// The selector value of `table` when it restricts `key`: `Some(variant)` if `key` is a key
    /// of another variant than the table's.
    fn excluded_by_variant<'t>(&self, table: Option<&'t Table>, key: &str) -> Option<&'t str> {
        let variants = self.variants.as_ref()?;
        let chosen = table?.get(variants.selector)?.as_str()?;
        let (_, own) = variants.cases.iter().find(|(name, _)| *name == chosen)?;
        let elsewhere = variants.cases.iter().any(|(_, keys)| keys.contains(&key));
        (elsewhere && !own.contains(&key)).then_some(chosen)
    }
}

use Field::{Count, Float, Numbers, Signed, Table as Sub, Tables, Text};

const NAME: Field = Text("a name");
const MATERIAL_NAME: Field = Text("a material name");
const NODE_REF: Field = Text("a node reference");

static TOP: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("description", Text("a description")),
        ("material", Tables(&MATERIAL, Select::Name)),
        ("shaft", Tables(&SHAFT, Select::Name)),
        ("body", Tables(&BODY, Select::Name)),
        ("spring", Tables(&SPRING, Select::Name)),
        ("mass", Tables(&MASS, Select::Name)),
        ("bearing", Tables(&BEARING, Select::Name)),
        ("mesh", Tables(&MESH, Select::Name)),
        ("coupling", Tables(&COUPLING, Select::Name)),
        ("excitation", Tables(&EXCITATION, Select::Name)),
        ("unbalance", Tables(&UNBALANCE, Select::Name)),
        ("housing", Sub(&HOUSING)),
        ("operating", Sub(&OPERATING)),
        ("analysis", Sub(&ANALYSIS)),
    ],
    variants: None,
};

static MATERIAL: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("density", Float),
        ("youngs_modulus", Float),
        ("poisson_ratio", Float),
        ("shear_modulus", Float),
    ],
    variants: None,
};

static SHAFT: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("axis", Numbers),
        ("nodes", Numbers),
        ("material", MATERIAL_NAME),
        ("damping", Sub(&DAMPING)),
        ("section", Tables(&SECTION, Select::Index)),
        ("disc", Tables(&DISC, Select::Name)),
        ("gear", Tables(&GEAR, Select::Name)),
    ],
    variants: None,
};

static DAMPING: Schema = Schema {
    fields: &[("alpha", Float), ("beta", Float), ("modal_ratio", Float), ("modal_ratios", Numbers)],
    variants: None,
};

static SECTION: Schema = Schema {
    fields: &[
        ("from", Count),
        ("to", Count),
        ("outer_diameter", Float),
        ("inner_diameter", Float),
        ("material", MATERIAL_NAME),
    ],
    variants: None,
};

static DISC: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("node", Count),
        ("mass", Float),
        ("polar_inertia", Float),
        ("diametral_inertia", Float),
        ("outer_diameter", Float),
        ("inner_diameter", Float),
        ("width", Float),
        ("material", MATERIAL_NAME),
    ],
    variants: None,
};

static GEAR: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("node", Count),
        ("teeth", Count),
        ("normal_module", Float),
        ("pressure_angle", Float),
        ("helix_angle", Float),
        ("hand", Text("a helix hand (\"right\" or \"left\")")),
        ("face_width", Float),
        ("profile_shift", Float),
        ("addendum_coefficient", Float),
        ("free_rotating", Text("a boolean")),
        ("bore_diameter", Float),
        ("material", MATERIAL_NAME),
        ("mass", Float),
        ("polar_inertia", Float),
        ("diametral_inertia", Float),
    ],
    variants: None,
};

static BODY: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("position", Numbers),
        ("mass", Float),
        ("inertia", Numbers),
        ("speed_of", Text("a shaft name")),
    ],
    variants: None,
};

static SPRING: Schema = Schema {
    fields: &[("name", NAME), ("node", NODE_REF), ("to", NODE_REF), ("stiffness", Numbers), ("damping", Numbers)],
    variants: None,
};

static MASS: Schema =
    Schema { fields: &[("name", NAME), ("node", NODE_REF), ("mass", Float), ("inertia", Numbers)], variants: None };

static BEARING: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("inner", NODE_REF),
        ("outer", NODE_REF),
        ("kind", Text("a bearing kind (\"linear\" or \"rolling\")")),
        ("kxx", Float),
        ("kyy", Float),
        ("kxy", Float),
        ("kyx", Float),
        ("kzz", Float),
        ("cxx", Float),
        ("cyy", Float),
        ("cxy", Float),
        ("cyx", Float),
        ("czz", Float),
        ("krx", Float),
        ("kry", Float),
        ("elements", Count),
        ("element", Text("a rolling element (\"ball\" or \"roller\")")),
        ("contact_stiffness", Float),
        ("clearance", Float),
        ("diametral_clearance", Float),
        ("contact_angle", Float),
        ("pitch_diameter", Float),
        ("element_diameter", Float),
        ("damping_factor", Float),
        ("initial_angle", Float),
        ("axial", Text("an axial law (\"free\", \"locating\", \"one-sided\" or \"one-sided-reverse\")")),
        ("axial_stiffness", Float),
        ("axial_clearance", Float),
    ],
    variants: Some(Variants {
        selector: "kind",
        cases: &[("linear", crate::file::LINEAR_BEARING_KEYS), ("rolling", crate::file::ROLLING_BEARING_KEYS)],
    }),
};

static MESH: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("driving", Text("a gear name")),
        ("driven", Text("a gear name")),
        ("backlash", Float),
        ("stiffness_model", Text("a stiffness model (\"constant\" or \"cai\")")),
        ("single_pair_stiffness", Float),
        ("mean_stiffness", Float),
        ("stiffness_phase", Float),
        ("damping", Float),
        ("damping_mode", Text("a damping mode (\"always\" or \"contact\")")),
        ("damping_reference", Float),
        ("transmission_error", Sub(&TRANSMISSION_ERROR)),
    ],
    variants: None,
};

static TRANSMISSION_ERROR: Schema = Schema { fields: &[("amplitudes", Numbers), ("phases", Numbers)], variants: None };

static COUPLING: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("node", NODE_REF),
        ("side", Text("a coupling side (\"drive\" or \"brake\")")),
        ("torsional_stiffness", Float),
        ("torsional_damping", Float),
    ],
    variants: None,
};

static EXCITATION: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("node", NODE_REF),
        ("component", Text("a component (ux, uy, uz, rx, ry or rz)")),
        ("amplitude", Float),
        ("phase", Float),
        ("frequency_hz", Float),
        ("order", Float),
    ],
    variants: None,
};

static UNBALANCE: Schema =
    Schema { fields: &[("name", NAME), ("node", NODE_REF), ("magnitude", Float), ("phase", Float)], variants: None };

static HOUSING: Schema = Schema {
    fields: &[
        ("name", NAME),
        ("generated", Sub(&GENERATED)),
        ("imported", Sub(&IMPORTED)),
        ("modes", Count),
        ("damping", Sub(&DAMPING)),
        ("seat", Tables(&SEAT, Select::Name)),
        ("support", Tables(&SUPPORT, Select::Index)),
    ],
    variants: None,
};

static GENERATED: Schema = Schema {
    fields: &[
        ("length", Float),
        ("width", Float),
        ("height", Float),
        ("wall_thickness", Float),
        ("element_size", Float),
        ("material", MATERIAL_NAME),
    ],
    variants: None,
};

static IMPORTED: Schema = Schema {
    fields: &[
        ("mass", Text("a file path")),
        ("stiffness", Text("a file path")),
        ("damping", Text("a file path")),
        ("nodes", Text("a file path")),
    ],
    variants: None,
};

static SEAT: Schema = Schema { fields: &[("name", NAME), ("node", Count), ("ring", Sub(&RING))], variants: None };

static RING: Schema = Schema { fields: &[("center", Numbers), ("radius", Float)], variants: None };

static SUPPORT: Schema = Schema {
    fields: &[("node", Count), ("position", Numbers), ("stiffness", Numbers), ("damping", Numbers)],
    variants: None,
};

static OPERATING: Schema = Schema {
    fields: &[("driving_shaft", Text("a shaft name")), ("speed_rpm", Float), ("spin", Signed), ("load_twist", Float)],
    variants: None,
};

static ANALYSIS: Schema =
    Schema { fields: &[("modes", Count), ("t_end", Float), ("rtol", Float), ("atol", Float)], variants: None };

/// Whether a schema has a numeric key anywhere below it.
fn has_numbers(schema: &Schema) -> bool {
    schema.fields.iter().any(|(_, f)| match f {
        Float | Count | Signed | Numbers => true,
        Text(_) => false,
        Sub(s) | Tables(s, _) => has_numbers(s),
    })
}

/// The numeric keys a table may hold, relative to it, for messages: `backlash`,
/// `nodes.<index>`, `damping.alpha`, `section.<index>.…`, `gear.<name>.…`.
fn numeric_children(schema: &Schema, table: Option<&Table>) -> Vec<String> {
    let mut out = Vec::new();
    for &(key, field) in schema.fields {
        if schema.excluded_by_variant(table, key).is_some() {
            continue;
        }
        match field {
            Float | Count | Signed => out.push(key.to_string()),
            Numbers => out.push(format!("{key}.<index>")),
            Text(_) => {}
            Sub(sub) => {
                let inner = table.and_then(|t| t.get(key)).and_then(Value::as_table);
                out.extend(numeric_children(sub, inner).into_iter().map(|k| format!("{key}.{k}")));
            }
            Tables(sub, select) => {
                if has_numbers(sub) {
                    let what = if select == Select::Name { "<name>" } else { "<index>" };
                    out.push(format!("{key}.{what}.…"));
                }
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Path segments.

fn is_bare(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// A segment as written in a path: bare, or quoted when it needs to be.
fn quote(segment: &str) -> String {
    if !segment.is_empty() && segment.chars().all(is_bare) {
        segment.to_string()
    } else {
        let mut out = String::from("\"");
        for c in segment.chars() {
            if c == '"' || c == '\\' {
                out.push('\\');
            }
            out.push(c);
        }
        out.push('"');
        out
    }
}

fn join(prefix: &str, segment: &str) -> String {
    if prefix.is_empty() {
        quote(segment)
    } else {
        format!("{prefix}.{}", quote(segment))
    }
}

/// Splits a key path into its segments (quotes removed, escapes resolved).
fn split_path(path: &str) -> Result<Vec<String>, KeyPathError> {
    let err = |reason: String| KeyPathError::Syntax { path: path.to_string(), reason };
    if path.is_empty() {
        return Err(err("the path is empty".into()));
    }
    let mut segments = Vec::new();
    let mut chars = path.chars().peekable();
    loop {
        let mut segment = String::new();
        let more;
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    None => return Err(err("a quoted segment is not closed".into())),
                    Some('"') => break,
                    Some('\\') => match chars.next() {
                        Some(c @ ('"' | '\\')) => segment.push(c),
                        _ => return Err(err("the only escapes in a quoted segment are \\\" and \\\\".into())),
                    },
                    Some(c) => segment.push(c),
                }
            }
            more = match chars.next() {
                None => false,
                Some('.') => true,
                Some(c) => return Err(err(format!("`{c}` follows a quoted segment; expected `.`"))),
            };
        } else {
            loop {
                match chars.next() {
                    None => {
                        more = false;
                        break;
                    }
                    Some('.') => {
                        more = true;
                        break;
                    }
                    Some(c) if is_bare(c) => segment.push(c),
                    Some(c) => {
                        return Err(err(format!("`{c}` is not allowed in a bare segment (quote the segment: \"...\")")))
                    }
                }
            }
            if segment.is_empty() {
                return Err(err("a segment is empty".into()));
            }
        }
        segments.push(segment);
        if !more {
            return Ok(segments);
        }
    }
}

/// A 0-based index written canonically (digits, no sign, no leading zero).
fn parse_index(segment: &str) -> Option<usize> {
    let k: usize = segment.parse().ok()?;
    (k.to_string() == segment).then_some(k)
}

// ---------------------------------------------------------------------------------------------
// Resolution of a path against a model's value tree.

/// One step into the TOML tree.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// A resolved numeric key: where it is in the tree and what it accepts.
struct Leaf {
    steps: Vec<Step>,
    field: Field,
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn is_number(v: &Value) -> bool {
    matches!(v, Value::Integer(_) | Value::Float(_))
}

fn element_name(element: &Value) -> Option<&str> {
    element.as_table()?.get("name")?.as_str()
}

/// The selector of element `k` in the path syntax (unquoted).
fn selector(element: &Value, k: usize, select: Select) -> String {
    match (select, element_name(element)) {
        (Select::Name, Some(name)) => name.to_string(),
        _ => k.to_string(),
    }
}

/// The element a selector addresses: a name first, else the index of an unnamed element.
fn find_element(elements: &[Value], select: Select, wanted: &str) -> Option<usize> {
    if select == Select::Name {
        if let Some(k) = elements.iter().position(|e| element_name(e) == Some(wanted)) {
            return Some(k);
        }
    }
    let k = parse_index(wanted)?;
    let element = elements.get(k)?;
    (select == Select::Index || element_name(element).is_none()).then_some(k)
}

fn resolve(root: &Table, segments: &[String], path: &str) -> Result<Leaf, KeyPathError> {
    let path_s = || path.to_string();
    let mut schema: &Schema = &TOP;
    let mut table: Option<&Table> = Some(root);
    let mut steps = Vec::new();
    let mut here = String::new();
    let mut i = 0;
    loop {
        let Some(key) = segments.get(i) else {
            return Err(KeyPathError::Incomplete {
                path: path_s(),
                what: "a table".into(),
                next: numeric_children(schema, table),
            });
        };
        let Some(field) = schema.field(key) else {
            return Err(if steps.is_empty() {
                KeyPathError::UnknownTable {
                    path: path_s(),
                    table: key.clone(),
                    valid: TOP
                        .fields
                        .iter()
                        .filter(|(_, f)| matches!(f, Sub(s) | Tables(s, _) if has_numbers(s)))
                        .map(|(k, _)| k.to_string())
                        .collect(),
                }
            } else {
                KeyPathError::UnknownKey {
                    path: path_s(),
                    table: here,
                    key: key.clone(),
                    valid: numeric_children(schema, table),
                }
            });
        };
        if let Some(variant) = schema.excluded_by_variant(table, key) {
            let selector = schema.variants.as_ref().map_or("", |v| v.selector);
            return Err(KeyPathError::OtherVariant {
                path: path_s(),
                key: key.clone(),
                selector: selector.to_string(),
                variant: variant.to_string(),
                valid: numeric_children(schema, table),
            });
        }
        let value = table.and_then(|t| t.get(key.as_str()));
        let at = join(&here, key);
        let shape = |found: &Value, expected: &str| KeyPathError::Shape {
            path: path_s(),
            at: at.clone(),
            found: type_name(found).to_string(),
            expected: expected.to_string(),
        };
        steps.push(Step::Key(key.clone()));
        let rest = &segments[i + 1..];
        match field {
            Float | Count | Signed => {
                if let Some(v) = value.filter(|v| !is_number(v)) {
                    return Err(shape(v, "a number"));
                }
                if !rest.is_empty() {
                    return Err(KeyPathError::PastNumber { path: path_s(), number: at });
                }
                return Ok(Leaf { steps, field });
            }
            Numbers => {
                let Some(v) = value else {
                    return Err(KeyPathError::AbsentArray { path: path_s(), array: at });
                };
                let Some(items) = v.as_array() else {
                    return Err(shape(v, "an array of numbers"));
                };
                let Some(index) = rest.first() else {
                    return Err(KeyPathError::Incomplete {
                        path: path_s(),
                        what: format!("an array of {} numbers", items.len()),
                        next: (0..items.len()).map(|k| k.to_string()).collect(),
                    });
                };
                let Some(k) = parse_index(index).filter(|&k| k < items.len()) else {
                    return Err(KeyPathError::BadIndex {
                        path: path_s(),
                        array: at,
                        index: index.clone(),
                        len: items.len(),
                    });
                };
                let at = join(&at, index);
                if !is_number(&items[k]) {
                    return Err(KeyPathError::Shape {
                        path: path_s(),
                        at,
                        found: type_name(&items[k]).to_string(),
                        expected: "a number".into(),
                    });
                }
                if rest.len() > 1 {
                    return Err(KeyPathError::PastNumber { path: path_s(), number: at });
                }
                steps.push(Step::Index(k));
                return Ok(Leaf { steps, field: Float });
            }
            Text(what) => return Err(KeyPathError::NotNumeric { path: path_s(), what: what.to_string() }),
            Sub(sub) => {
                table = match value {
                    None => None,
                    Some(Value::Table(t)) => Some(t),
                    Some(v) => return Err(shape(v, "a table")),
                };
                schema = sub;
                here = at;
                i += 1;
            }
            Tables(sub, select) => {
                let elements: &[Value] = match value {
                    None => &[],
                    Some(Value::Array(a)) => a,
                    Some(v) => return Err(shape(v, "an array of tables")),
                };
                let existing = || elements.iter().enumerate().map(|(k, e)| selector(e, k, select)).collect::<Vec<_>>();
                let Some(wanted) = rest.first() else {
                    return Err(KeyPathError::Incomplete {
                        path: path_s(),
                        what: "an array of tables".into(),
                        next: existing(),
                    });
                };
                let Some(k) = find_element(elements, select, wanted) else {
                    return Err(KeyPathError::UnknownElement {
                        path: path_s(),
                        array: at,
                        selector: wanted.clone(),
                        existing: existing(),
                    });
                };
                let element = &elements[k];
                let Some(t) = element.as_table() else {
                    return Err(KeyPathError::Shape {
                        path: path_s(),
                        at: join(&at, wanted),
                        found: type_name(element).to_string(),
                        expected: "a table".into(),
                    });
                };
                steps.push(Step::Index(k));
                table = Some(t);
                schema = sub;
                here = join(&at, wanted);
                i += 2;
            }
        }
    }
}

/// The value a key of kind `field` takes for `value`, or why it cannot.
fn typed_value(field: Field, value: f64, path: &str) -> Result<Value, KeyPathError> {
    // 2^63: the first f64 above i64::MAX.
    const LIMIT: f64 = 9_223_372_036_854_775_808.0;
    let integer = value.fract() == 0.0 && (-LIMIT..LIMIT).contains(&value);
    match field {
        Count if integer && value >= 0.0 => Ok(Value::Integer(value as i64)),
        Signed if integer => Ok(Value::Integer(value as i64)),
        Count | Signed => Err(KeyPathError::NotInteger {
            path: path.to_string(),
            value,
            expected: if matches!(field, Count) { "a non-negative integer" } else { "an integer" }.into(),
        }),
        _ => Ok(Value::Float(value)),
    }
}

fn parse_tree(text: &str) -> Result<Table, KeyPathError> {
    toml::from_str::<Table>(text).map_err(|e| KeyPathError::Toml(e.to_string().trim_end().to_string()))
}

fn value_at<'t>(root: &'t Table, steps: &[Step]) -> Option<&'t Value> {
    let (Step::Key(first), rest) = steps.split_first()? else { return None };
    let mut value = root.get(first.as_str())?;
    for step in rest {
        value = match (value, step) {
            (Value::Table(t), Step::Key(k)) => t.get(k.as_str())?,
            (Value::Array(a), Step::Index(k)) => a.get(*k)?,
            _ => return None,
        };
    }
    Some(value)
}

/// Puts `new` at `steps`, creating absent tables on the way; `None` when the tree has another
/// shape.
fn put(table: &mut Table, steps: &[Step], new: Value) -> Option<()> {
    let (Step::Key(key), rest) = steps.split_first()? else { return None };
    if rest.is_empty() {
        table.insert(key.clone(), new);
        return Some(());
    }
    let mut value = table.entry(key.clone()).or_insert_with(|| Value::Table(Table::new()));
    let mut rest = rest;
    loop {
        match (value, rest.first()?) {
            (Value::Table(t), Step::Key(_)) => return put(t, rest, new),
            (Value::Array(a), Step::Index(k)) => {
                let item = a.get_mut(*k)?;
                if rest.len() == 1 {
                    *item = new;
                    return Some(());
                }
                value = item;
                rest = &rest[1..];
            }
            _ => return None,
        }
    }
}

/// `text` with the number literal `lit` put at `steps` by a textual edit, so that comments and
/// layout survive: a present value is replaced; an absent key is written on a line of its own
/// below the header of the deepest table on its way that the text has (with dotted keys for the
/// tables that are absent, `damping.modal_ratio = 0.02`), or into that inline table, or as a new
/// table at the end of the document. `None` where the text's structure does not allow that
/// (implicit tables, dotted-key tables); the caller checks the result either way.
fn edit_in_place(text: &str, steps: &[Step], lit: &str) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    let doc = DeTable::parse(text).ok()?;
    let splice =
        |at: usize, insert: &str, upto: usize| Some(format!("{}{insert}{}", text.get(..at)?, text.get(upto..)?));

    // Follow the steps as far as the text has them.
    let mut owner = None; // the deepest table reached; `None` for the document itself
    let mut table: &DeTable<'_> = doc.get_ref();
    let mut k = 0;
    while k < steps.len() {
        let Step::Key(key) = &steps[k] else { return None };
        let Some(mut value) = table.get(key.as_str()) else { break };
        if let (DeValue::Array(items), Some(Step::Index(i))) = (value.get_ref(), steps.get(k + 1)) {
            value = items.get(*i)?;
            k += 1;
        }
        if k + 1 == steps.len() {
            let span = value.span();
            return splice(span.start, lit, span.end);
        }
        let DeValue::Table(t) = value.get_ref() else { return None };
        owner = Some(value);
        table = t;
        k += 1;
    }

    // Absent from here: only keys remain (elements of arrays are never created).
    let keys = steps[k..]
        .iter()
        .map(|s| match s {
            Step::Key(key) if key.chars().all(is_bare) && !key.is_empty() => Some(key.as_str()),
            _ => None,
        })
        .collect::<Option<Vec<_>>>()?;
    let Some(owner) = owner else {
        let (first, rest) = keys.split_first()?;
        if rest.is_empty() {
            return None;
        }
        let sep = if text.is_empty() || text.ends_with('\n') { "" } else { "\n" };
        return Some(format!("{text}{sep}\n[{first}]\n{} = {lit}\n", rest.join(".")));
    };
    let line = format!("{} = {lit}", keys.join("."));
    let span = owner.span();
    let written = text.get(span.clone())?;
    if written.starts_with('[') {
        // A table header: the new line goes right below it.
        match text.get(span.end..)?.find('\n') {
            Some(n) => splice(span.end + n + 1, &format!("{line}\n"), span.end + n + 1),
            None => Some(format!("{text}\n{line}\n")),
        }
    } else if written.starts_with('{') && written.ends_with('}') {
        // An inline table: the new entry goes before its closing brace.
        let body_end = span.start + written[..written.len() - 1].trim_end().len();
        let separator = if table.is_empty() { " " } else { ", " };
        splice(body_end, &format!("{separator}{line}"), body_end)
    } else {
        None
    }
}

/// A TOML literal of a number value (floats in Rust's shortest round-trip form, which is valid
/// TOML for finite values: `2e-5`, `7850.0`).
fn literal(value: &Value) -> Option<String> {
    match value {
        Value::Integer(i) => Some(i.to_string()),
        Value::Float(f) if f.is_finite() => Some(format!("{f:?}")),
        _ => None,
    }
}

// ---------------------------------------------------------------------------------------------
// Public API.

/// Every numeric key path present in a model text, in schema order (the order of
/// `docs/model-reference.md`), array elements in file order.
///
/// Arrays of numbers contribute one path per element (`shaft.driving.nodes.0`, …). Absent
/// optional keys are not listed, though [`set_number`] accepts them.
pub fn numeric_keys(text: &str) -> Result<Vec<String>, KeyPathError> {
    fn walk(schema: &Schema, table: &Table, prefix: &str, out: &mut Vec<String>) {
        for &(key, field) in schema.fields {
            let Some(value) = table.get(key) else { continue };
            if schema.excluded_by_variant(Some(table), key).is_some() {
                continue;
            }
            let here = join(prefix, key);
            match (field, value) {
                (Float | Count | Signed, v) if is_number(v) => out.push(here),
                (Numbers, Value::Array(items)) => out
                    .extend(items.iter().enumerate().filter(|(_, v)| is_number(v)).map(|(k, _)| format!("{here}.{k}"))),
                (Sub(sub), Value::Table(t)) => walk(sub, t, &here, out),
                (Tables(sub, select), Value::Array(elements)) => {
                    for (k, element) in elements.iter().enumerate() {
                        if let Some(t) = element.as_table() {
                            walk(sub, t, &join(&here, &selector(element, k, select)), out);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let tree = parse_tree(text)?;
    let mut out = Vec::new();
    walk(&TOP, &tree, "", &mut out);
    Ok(out)
}

/// The value of a numeric key: `Ok(None)` when the key is absent from the text but may be set
/// (an optional key).
pub fn get_number(text: &str, path: &str) -> Result<Option<f64>, KeyPathError> {
    let segments = split_path(path)?;
    let tree = parse_tree(text)?;
    let leaf = resolve(&tree, &segments, path)?;
    Ok(value_at(&tree, &leaf.steps).and_then(|v| match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }))
}

/// The model text with the numeric key at `path` set to `value`.
///
/// Integer keys (tooth counts, node indices, numbers of modes, `spin`) take only integral
/// values and are written as TOML integers; every other numeric key is written as a float.
/// An absent optional key is added, with the tables on the way to it (`analysis.t_end` adds
/// `[analysis]` if needed); arrays and elements of arrays of tables are never created.
///
/// The text is edited, not rewritten, so comments and layout survive: a present value's literal
/// is replaced; an absent key goes on a new line below the header of its table (dotted, like
/// `damping.modal_ratio = 0.02`, when tables on the way are absent too), or into its inline
/// table, or under a new `[table]` at the end. Where the text's structure allows no such edit
/// (implicit tables, dotted-key tables), the document is re-serialised from its value tree: the
/// same values, without comments, keys sorted. Either way the result is checked to parse to the
/// original value tree with only this value changed.
///
/// The result is not validated: a value outside a key's range (a negative diameter) is the
/// validator's to report, with its line and column.
pub fn set_number(text: &str, path: &str, value: f64) -> Result<String, KeyPathError> {
    if !value.is_finite() {
        return Err(KeyPathError::NonFinite { path: path.to_string(), value });
    }
    let segments = split_path(path)?;
    let mut tree = parse_tree(text)?;
    let leaf = resolve(&tree, &segments, path)?;
    let new = typed_value(leaf.field, value, path)?;
    let rewrite = |reason: String| KeyPathError::Rewrite { path: path.to_string(), reason };
    put(&mut tree, &leaf.steps, new.clone()).ok_or_else(|| rewrite("the value tree has another shape".into()))?;
    if let Some(edited) = literal(&new).and_then(|lit| edit_in_place(text, &leaf.steps, &lit)) {
        if parse_tree(&edited).as_ref() == Ok(&tree) {
            return Ok(edited);
        }
    }
    let out = toml::to_string(&tree).map_err(|e| rewrite(e.to_string()))?;
    if parse_tree(&out).as_ref() != Ok(&tree) {
        return Err(rewrite("the serialised document does not parse back to the same values".into()));
    }
    Ok(out)
}

/// Splits `PATH=VALUE` (as given to `--set`) into a well-formed path and a finite number.
///
/// The split is at the last `=` (a value never contains one; a quoted name may); both sides are
/// trimmed. The value is a decimal number as Rust reads it (`4.2e8`, `12e-6`, `-1`, `.5`).
pub fn parse_assignment(text: &str) -> Result<(String, f64), KeyPathError> {
    let err = |reason: String| KeyPathError::Assignment { text: text.to_string(), reason };
    let Some((path, value)) = text.rsplit_once('=') else {
        return Err(err("there is no `=`".into()));
    };
    let (path, value) = (path.trim(), value.trim());
    if path.is_empty() {
        return Err(err("the path before `=` is empty".into()));
    }
    split_path(path)?;
    if value.is_empty() {
        return Err(err("the value after `=` is empty".into()));
    }
    let number: f64 = value.parse().map_err(|_| err(format!("`{value}` is not a number")))?;
    if !number.is_finite() {
        return Err(KeyPathError::NonFinite { path: path.to_string(), value: number });
    }
    Ok((path.to_string(), number))
}

/// A stable hash of a model text's meaning: BLAKE3 (64 hex digits) of a canonical serialisation
/// of its TOML value tree.
///
/// Comments, whitespace, key order, table style (inline or standard, dotted keys) and number
/// spelling (`7850`, `7850.0`, `7.85e3`) do not change it; any value does, including names and
/// the description. A key written with its default value differs from the key left out (the
/// hash is of the file, not of the validated model).
pub fn model_hash(text: &str) -> Result<String, KeyPathError> {
    let tree = parse_tree(text)?;
    let mut hasher = blake3::Hasher::new();
    hasher.update(b"gearvib model hash v1\0");
    Canonical(&mut hasher).table(&tree);
    Ok(hasher.finalize().to_hex().to_string())
}

/// The canonical serialisation hashed by [`model_hash`]: type tag, length prefixes, tables in
/// key order, numbers as f64 bits.
struct Canonical<'h>(&'h mut blake3::Hasher);

impl Canonical<'_> {
    fn bytes(&mut self, tag: u8, bytes: &[u8]) {
        self.0.update(&[tag]);
        self.0.update(&(bytes.len() as u64).to_le_bytes());
        self.0.update(bytes);
    }

    fn table(&mut self, table: &Table) {
        let mut entries: Vec<_> = table.iter().collect();
        entries.sort_by(|a, b| a.0.cmp(b.0));
        self.0.update(b"t");
        self.0.update(&(entries.len() as u64).to_le_bytes());
        for (key, value) in entries {
            self.bytes(b'k', key.as_bytes());
            self.value(value);
        }
    }

    fn value(&mut self, value: &Value) {
        // Integers that an f64 holds exactly hash as that f64, so `7850` and `7850.0` agree.
        const EXACT: u64 = 1 << 53;
        match value {
            Value::String(s) => self.bytes(b's', s.as_bytes()),
            Value::Integer(i) if i.unsigned_abs() <= EXACT => self.float(*i as f64),
            Value::Integer(i) => self.bytes(b'i', &i.to_le_bytes()),
            Value::Float(f) => self.float(*f),
            Value::Boolean(b) => self.bytes(b'b', &[u8::from(*b)]),
            Value::Datetime(d) => self.bytes(b'd', d.to_string().as_bytes()),
            Value::Array(items) => {
                self.0.update(b"a");
                self.0.update(&(items.len() as u64).to_le_bytes());
                for item in items {
                    self.value(item);
                }
            }
            Value::Table(t) => self.table(t),
        }
    }

    fn float(&mut self, f: f64) {
        let bits = if f.is_nan() { f64::NAN.to_bits() } else { f.to_bits() };
        self.bytes(b'f', &bits.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::file::*;
    use serde::de::DeserializeOwned;

    /// The error message of deserialising `src` as `T` (`None` when it deserialises).
    fn probe<T: DeserializeOwned>(src: &str) -> Option<String> {
        toml::from_str::<T>(src).err().map(|e| e.message().to_string())
    }

    /// The fields serde knows for `T`, from its "unknown field" message.
    fn serde_fields(probe: fn(&str) -> Option<String>) -> Vec<String> {
        let message = probe("__probe__ = 0").expect("an unknown key is refused");
        let (_, expected) = message.split_once("expected").expect(&message);
        expected.split('`').skip(1).step_by(2).map(str::to_string).collect()
    }

    /// Every key of every serde type of `crate::file` is in the schema, in the same order, with
    /// the same kind: numbers take numbers, counts refuse floats, arrays of numbers refuse
    /// strings as elements, and the rest refuse numbers.
    #[test]
    fn schema_mirrors_the_file_types() {
        type Probe = fn(&str) -> Option<String>;
        let pairs: &[(&str, &Schema, Probe)] = &[
            ("ModelFile", &TOP, probe::<ModelFile>),
            ("MaterialDef", &MATERIAL, probe::<MaterialDef>),
            ("ShaftDef", &SHAFT, probe::<ShaftDef>),
            ("DampingDef", &DAMPING, probe::<DampingDef>),
            ("SectionDef", &SECTION, probe::<SectionDef>),
            ("DiscDef", &DISC, probe::<DiscDef>),
            ("GearDef", &GEAR, probe::<GearDef>),
            ("BodyDef", &BODY, probe::<BodyDef>),
            ("SpringDef", &SPRING, probe::<SpringDef>),
            ("MassDef", &MASS, probe::<MassDef>),
            ("BearingDef", &BEARING, probe::<BearingDef>),
            ("MeshDef", &MESH, probe::<MeshDef>),
            ("TransmissionErrorDef", &TRANSMISSION_ERROR, probe::<TransmissionErrorDef>),
            ("CouplingDef", &COUPLING, probe::<CouplingDef>),
            ("ExcitationDef", &EXCITATION, probe::<ExcitationDef>),
            ("UnbalanceDef", &UNBALANCE, probe::<UnbalanceDef>),
            ("HousingDef", &HOUSING, probe::<HousingDef>),
            ("GeneratedHousingDef", &GENERATED, probe::<GeneratedHousingDef>),
            ("ImportedHousingDef", &IMPORTED, probe::<ImportedHousingDef>),
            ("SeatDef", &SEAT, probe::<SeatDef>),
            ("RingDef", &RING, probe::<RingDef>),
            ("SupportDef", &SUPPORT, probe::<SupportDef>),
            ("OperatingDef", &OPERATING, probe::<OperatingDef>),
            ("AnalysisDef", &ANALYSIS, probe::<AnalysisDef>),
        ];
        assert_eq!(serde_fields(probe::<ModelFile>), MODEL_FILE_FIELDS);
        for &(name, schema, probe) in pairs {
            let keys: Vec<&str> = schema.fields.iter().map(|(k, _)| *k).collect();
            assert_eq!(serde_fields(probe), keys, "{name}: keys");
            for &(key, field) in schema.fields {
                let says = |src: String| probe(&src).unwrap_or_default();
                let ctx = format!("{name}.{key}");
                match field {
                    Float => {
                        assert!(says(format!("{key} = \"x\"")).contains("expected f64"), "{ctx}");
                    }
                    Count => {
                        assert!(says(format!("{key} = 1.5")).contains("expected a non-negative integer"), "{ctx}");
                        assert!(says(format!("{key} = -1")).contains("expected a non-negative integer"), "{ctx}");
                    }
                    Signed => {
                        assert!(says(format!("{key} = 1.5")).contains("expected i64"), "{ctx}");
                        assert!(!says(format!("{key} = -1")).contains(key), "{ctx}");
                    }
                    Numbers => {
                        assert!(says(format!("{key} = [\"x\"]")).contains("expected f64"), "{ctx}");
                    }
                    Text(_) => {
                        let m = probe(&format!("{key} = 1.5")).expect(&ctx);
                        assert!(!m.contains("f64") && !m.contains("integer") && !m.contains("struct"), "{ctx}: {m}");
                    }
                    Sub(_) => {
                        assert!(says(format!("{key} = 1.5")).contains("expected struct"), "{ctx}");
                    }
                    Tables(..) => {
                        assert!(says(format!("{key} = [1.5]")).contains("expected struct"), "{ctx}");
                    }
                }
            }
        }
        // Every table of the schema is probed above (none is left out of `pairs`). A schema
        // used at several places (`DAMPING`: shafts and housing) is one table type, counted once.
        fn collect(schema: &'static Schema, seen: &mut Vec<*const Schema>) {
            if seen.contains(&(schema as *const Schema)) {
                return;
            }
            seen.push(schema);
            for (_, f) in schema.fields {
                if let Sub(s) | Tables(s, _) = f {
                    collect(s, seen);
                }
            }
        }
        let mut seen = Vec::new();
        collect(&TOP, &mut seen);
        assert_eq!(seen.len(), pairs.len());
        for &(name, schema, _) in pairs {
            assert!(seen.contains(&(schema as *const Schema)), "{name} is not reachable from the top");
        }
    }

    #[test]
    fn paths_split_into_bare_and_quoted_segments() {
        let ok = |p: &str| split_path(p).unwrap();
        assert_eq!(ok("mesh.G1.backlash"), ["mesh", "G1", "backlash"]);
        assert_eq!(
            ok("shaft.driving.section.2.outer_diameter"),
            ["shaft", "driving", "section", "2", "outer_diameter"]
        );
        assert_eq!(ok(r#"material."steel 1.4301".density"#), ["material", "steel 1.4301", "density"]);
        assert_eq!(ok(r#"a."q\"u\\o".b"#), ["a", r#"q"u\o"#, "b"]);
        assert_eq!(ok(r#""x""#), ["x"]);
        for (bad, why) in [
            ("", "empty"),
            ("mesh..backlash", "empty"),
            ("mesh.", "empty"),
            (".mesh", "empty"),
            ("mesh.G 1.backlash", "not allowed"),
            (r#"mesh."G1.backlash"#, "not closed"),
            (r#"mesh."G1"x.backlash"#, "follows a quoted segment"),
            (r#"mesh."G\n1".backlash"#, "escapes"),
        ] {
            let e = split_path(bad).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains(&format!("`{bad}`")), "{bad:?}: {e}");
        }
        for segment in ["G1-pinion", "steel 1.4301", "a\"b", "back\\slash", "", "ü"] {
            assert_eq!(split_path(&quote(segment)).unwrap(), [segment], "{segment:?}");
        }
    }

    #[test]
    fn indices_are_canonical() {
        assert_eq!(parse_index("0"), Some(0));
        assert_eq!(parse_index("12"), Some(12));
        for bad in ["01", "+1", "-1", "1.0", "x", ""] {
            assert_eq!(parse_index(bad), None, "{bad}");
        }
    }
}
