//! Validation: [`ModelFile`] → [`Model`], collecting every error.
//!
//! Each check records an error and goes on with the offending value (numbers) or skips the item
//! (references), so that one run reports everything that is wrong. A [`Model`] is returned only
//! when no error was found, so the values computed from invalid data never escape. Nothing here
//! indexes with user data (`get` everywhere), so no input can panic.

use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, PI};
use std::ops::Range;
use std::path::PathBuf;

use serde_spanned::Spanned;

use crate::error::{ModelError, ModelErrors};
use crate::file::*;
use crate::model::*;

/// Validates `file`; `src` is its source text when it came from TOML (for line numbers).
pub(crate) fn validate(
    file: ModelFile,
    src: Option<&str>,
    label: &str,
    options: ValidateOptions,
) -> Result<Model, ModelErrors> {
    let mut c = Ctx { src, file: label, errors: Vec::new() };
    let model = c.model(&file);
    if c.errors.is_empty() {
        let mut model = Model { source: file, options, ..model };
        c.speeds(&model);
        if c.errors.is_empty() {
            // Plausibility only on a model that is otherwise valid: its checks rely on resolved
            // references and would only repeat an error found above.
            let found = crate::plausibility::check(&model, src, label, options);
            if found.errors.is_empty() {
                model.warnings = found.warnings;
                return Ok(model);
            }
            c.errors = found.errors;
        }
    }
    Err(ModelErrors::sorted(c.errors))
}

/// How a number is constrained.
#[derive(Clone, Copy)]
enum Rule {
    /// Any finite value.
    Finite,
    /// > 0.
    Positive,
    /// >= 0.
    NonNegative,
    /// In an interval; `true` = bound included.
    Interval(f64, bool, f64, bool),
}

/// `path.key`
fn k(path: &str, key: &str) -> String {
    format!("{path}.{key}")
}

/// `path[i]`
fn ix(path: &str, i: usize) -> String {
    format!("{path}[{i}]")
}

/// The last key of a path (`shaft[0].section[1].outer_diameter` → `outer_diameter`).
fn last_key(path: &str) -> &str {
    let tail = path.rsplit('.').next().unwrap_or(path);
    tail.split('[').next().unwrap_or(tail)
}

/// The last key with a trailing index kept (`nodes[2]`).
fn last_segment(path: &str) -> &str {
    path.rsplit('.').next().unwrap_or(path)
}

fn bound(x: f64) -> String {
    if (x - FRAC_PI_2).abs() < 1e-15 {
        "pi/2".to_string()
    } else {
        crate::error::exact(x)
    }
}

fn differs(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-9 * a.abs().max(b.abs())
}

fn one_of(names: &[String]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    format!("one of {}", quoted.join(", "))
}

/// Keys of a table with the span of their value when present.
type KeySpans<'a> = [(&'a str, Option<Range<usize>>)];

/// A material reference resolved (or not).
#[derive(Clone)]
enum MatState {
    /// No material given.
    Absent,
    /// Given but unknown (already reported: do not report "missing" again).
    Unknown,
    /// Resolved.
    Known(Material),
}

impl MatState {
    fn or(&self, fallback: &MatState) -> MatState {
        match self {
            MatState::Absent => fallback.clone(),
            other => other.clone(),
        }
    }
}

/// What a subsystem offers to node references.
enum SubKind {
    Shaft { nodes: usize },
    Body,
    Housing { seats: Vec<String> },
}

struct Topology {
    names: Vec<String>,
    kinds: Vec<SubKind>,
}

impl Topology {
    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// First definition of a name: key path and span.
struct NameSet {
    kind: &'static str,
    seen: HashMap<String, (String, Range<usize>)>,
}

impl NameSet {
    fn new(kind: &'static str) -> Self {
        NameSet { kind, seen: HashMap::new() }
    }
}

struct Ctx<'a> {
    src: Option<&'a str>,
    file: &'a str,
    errors: Vec<ModelError>,
}

impl Ctx<'_> {
    // ---------------------------------------------------------------- reporting

    fn report(&mut self, path: &str, span: Range<usize>, message: impl Into<String>, expected: Option<String>) {
        let span = self.src.map(|_| span);
        self.errors.push(ModelError::new(self.file, path, self.src, span, message, expected));
    }

    fn at<T>(&mut self, path: &str, v: &Spanned<T>, message: impl Into<String>, expected: Option<String>) {
        self.report(path, v.span(), message, expected);
    }

    fn line_of(&self, span: &Range<usize>) -> Option<usize> {
        let src = self.src?;
        let before = src.get(..span.start.min(src.len()))?;
        Some(before.matches('\n').count() + 1)
    }

    // ---------------------------------------------------------------- scalars

    /// Checks a number against a rule; returns it as is (errors are recorded).
    fn num(&mut self, path: &str, v: &Num, rule: Rule, what: &str) -> f64 {
        let x = *v.get_ref();
        let key = last_segment(path).to_string();
        if !x.is_finite() {
            let found = if x.is_nan() {
                "nan"
            } else if x > 0.0 {
                "inf"
            } else {
                "-inf"
            };
            self.at(path, v, format!("{key} must be finite, found {found}"), Some(format!("a finite {what}")));
            return x;
        }
        match rule {
            Rule::Finite => {}
            Rule::Positive => {
                if x <= 0.0 {
                    self.at(path, v, format!("{key} must be positive"), Some(format!("a positive {what}")));
                }
            }
            Rule::NonNegative => {
                if x < 0.0 {
                    self.at(path, v, format!("{key} must not be negative"), Some(format!("a non-negative {what}")));
                }
            }
            Rule::Interval(lo, lo_in, hi, hi_in) => {
                let ok_lo = if lo_in { x >= lo } else { x > lo };
                let ok_hi = if hi_in { x <= hi } else { x < hi };
                if !(ok_lo && ok_hi) {
                    let interval = format!(
                        "{}{}, {}{}",
                        if lo_in { '[' } else { '(' },
                        bound(lo),
                        bound(hi),
                        if hi_in { ']' } else { ')' }
                    );
                    self.at(
                        path,
                        v,
                        format!("{key} must be in {interval}, found {}", crate::error::exact(x)),
                        Some(format!("{what} in {interval}")),
                    );
                }
            }
        }
        x
    }

    /// An optional number: checked when present, else `default`.
    fn opt(&mut self, path: &str, key: &str, v: &Option<Num>, default: f64, rule: Rule, what: &str) -> f64 {
        match v {
            Some(v) => self.num(&k(path, key), v, rule, what),
            None => default,
        }
    }

    /// An integer with a lower bound.
    fn int_min(&mut self, path: &str, v: &Int, min: u64, what: &str) -> usize {
        let x = *v.get_ref();
        if x < min {
            let key = last_key(path).to_string();
            self.at(
                path,
                v,
                format!("{key} must be at least {min}, found {x}"),
                Some(format!("{what}, an integer >= {min}")),
            );
        }
        usize::try_from(x).unwrap_or(usize::MAX)
    }

    /// An integer in `min..=max`.
    fn int_range(&mut self, path: &str, v: &Int, min: u64, max: u64, what: &str) -> usize {
        let x = *v.get_ref();
        if x > max {
            let key = last_key(path).to_string();
            self.at(
                path,
                v,
                format!("{key} must be at most {max}, found {x}"),
                Some(format!("{what}, an integer in {min}..={max}")),
            );
            return usize::try_from(x).unwrap_or(usize::MAX);
        }
        self.int_min(path, v, min, what)
    }

    /// A list of numbers, each checked.
    fn list(&mut self, path: &str, v: &NumArray, rule: Rule, what: &str) -> Vec<f64> {
        v.get_ref().iter().enumerate().map(|(i, x)| self.num(&ix(path, i), x, rule, what)).collect()
    }

    /// A fixed-length array of numbers, e.g. `[x, y, z]`.
    fn array<const N: usize>(&mut self, path: &str, v: &NumArray, rule: Rule, what: &str, layout: &str) -> [f64; N] {
        let values = self.list(path, v, rule, what);
        let mut out = [0.0; N];
        if values.len() != N {
            let key = last_key(path).to_string();
            self.at(
                path,
                v,
                format!("{key} must have {N} values {layout}, found {}", values.len()),
                Some(format!("an array of {N} numbers {layout}")),
            );
        } else {
            for (o, x) in out.iter_mut().zip(values) {
                *o = x;
            }
        }
        out
    }

    fn opt_array<const N: usize>(
        &mut self,
        path: &str,
        key: &str,
        v: &Option<NumArray>,
        rule: Rule,
        what: &str,
        layout: &str,
    ) -> [f64; N] {
        match v {
            Some(v) => self.array::<N>(&k(path, key), v, rule, what, layout),
            None => [0.0; N],
        }
    }

    /// A non-empty name.
    fn name(&mut self, path: &str, v: &Str) -> String {
        let s = v.get_ref().clone();
        if s.trim().is_empty() {
            self.at(path, v, format!("{} must not be empty", last_key(path)), Some("a non-empty name".into()));
        }
        s
    }

    /// Records a name in a set of unique names; reports a duplicate.
    fn unique(&mut self, set: &mut NameSet, path: &str, v: &Str) {
        let name = v.get_ref();
        if let Some((first_path, first_span)) = set.seen.get(name) {
            let first = match self.line_of(first_span) {
                Some(line) => format!("line {line}, {first_path}"),
                None => first_path.clone(),
            };
            let message = format!("duplicate {} name `{name}` (first defined at {first})", set.kind);
            self.at(path, v, message, Some(format!("a {} name used only once", set.kind)));
        } else {
            set.seen.insert(name.clone(), (path.to_string(), v.span()));
        }
    }

    /// Resolves a material name.
    fn material(&mut self, materials: &[Material], path: &str, v: &Str) -> MatState {
        let name = v.get_ref();
        if let Some(m) = materials.iter().find(|m| &m.name == name) {
            return MatState::Known(m.clone());
        }
        let expected = if materials.is_empty() {
            "a material defined in a [[material]] table (none is defined)".to_string()
        } else {
            let names: Vec<String> = materials.iter().map(|m| m.name.clone()).collect();
            one_of(&names)
        };
        self.at(path, v, format!("unknown material `{name}`"), Some(expected));
        MatState::Unknown
    }

    fn opt_material(&mut self, materials: &[Material], path: &str, v: &Option<Str>) -> MatState {
        match v {
            Some(v) => self.material(materials, &k(path, "material"), v),
            None => MatState::Absent,
        }
    }

    /// A node index of a shaft with `n` nodes.
    fn node_index(&mut self, path: &str, v: &Int, n: usize, shaft: &str) -> Option<usize> {
        let i = *v.get_ref();
        match usize::try_from(i) {
            Ok(i) if i < n => Some(i),
            _ => {
                self.at(
                    path,
                    v,
                    format!("node index {i} out of range: shaft `{shaft}` has nodes 0 to {}", n.saturating_sub(1)),
                    Some(format!("a node index in 0..={}", n.saturating_sub(1))),
                );
                None
            }
        }
    }

    /// Resolves a node reference `"<subsystem>:<node>"` (or `"ground"` when allowed).
    fn endpoint(&mut self, topo: &Topology, path: &str, v: &Str, allow_ground: bool) -> Option<Endpoint> {
        let text = v.get_ref().as_str();
        let key = last_key(path).to_string();
        let form = if allow_ground {
            "a node reference `<subsystem>:<node>` or `ground`"
        } else {
            "a node reference `<subsystem>:<node>`"
        };
        if text == "ground" {
            if allow_ground {
                return Some(Endpoint::Ground);
            }
            self.at(path, v, format!("{key} cannot be `ground`"), Some(form.to_string()));
            return None;
        }
        let Some((sub, node)) = text.split_once(':') else {
            self.at(path, v, format!("invalid node reference `{text}`"), Some(form.to_string()));
            return None;
        };
        let Some(si) = topo.index(sub) else {
            let expected = if topo.names.is_empty() {
                "the name of a shaft, body or housing (none is defined)".to_string()
            } else {
                format!("a subsystem name, {}", one_of(&topo.names))
            };
            self.at(path, v, format!("unknown subsystem `{sub}` in node reference `{text}`"), Some(expected));
            return None;
        };
        let node_id = match topo.kinds.get(si) {
            Some(SubKind::Shaft { nodes }) => {
                let last = nodes.saturating_sub(1);
                match node.parse::<usize>() {
                    Ok(i) if i < *nodes => NodeId::Index(i),
                    Ok(i) => {
                        self.at(
                            path,
                            v,
                            format!("node index {i} out of range: shaft `{sub}` has nodes 0 to {last}"),
                            Some(format!("a node index in 0..={last}")),
                        );
                        return None;
                    }
                    Err(_) => {
                        self.at(
                            path,
                            v,
                            format!("invalid node `{node}` of shaft `{sub}` in `{text}`"),
                            Some(format!("a node index in 0..={last}")),
                        );
                        return None;
                    }
                }
            }
            Some(SubKind::Body) => {
                if node != "0" {
                    self.at(
                        path,
                        v,
                        format!("invalid node `{node}` of body `{sub}`: a body has only node 0"),
                        Some(format!("`{sub}:0`")),
                    );
                    return None;
                }
                NodeId::Index(0)
            }
            Some(SubKind::Housing { seats }) => match seats.iter().position(|s| s == node) {
                Some(i) => NodeId::Seat(i),
                None => {
                    let expected = if seats.is_empty() {
                        "a seat name (the housing has no [[housing.seat]])".to_string()
                    } else {
                        format!("a seat name, {}", one_of(seats))
                    };
                    self.at(path, v, format!("housing `{sub}` has no seat `{node}`"), Some(expected));
                    return None;
                }
            },
            None => return None,
        };
        Some(Endpoint::Node(NodeRef { subsystem: si, node: node_id }))
    }

    /// A node reference that must not be ground.
    fn node_ref(&mut self, topo: &Topology, path: &str, v: &Str) -> Option<NodeRef> {
        match self.endpoint(topo, path, v, false)? {
            Endpoint::Node(n) => Some(n),
            Endpoint::Ground => None,
        }
    }

    /// A node reference that must be a shaft node.
    fn shaft_node_ref(&mut self, topo: &Topology, path: &str, v: &Str, role: &str) -> Option<NodeRef> {
        let n = self.node_ref(topo, path, v)?;
        if let Some(kind) = topo.kinds.get(n.subsystem) {
            if !matches!(kind, SubKind::Shaft { .. }) {
                let what = if matches!(kind, SubKind::Body) { "body" } else { "housing" };
                let sub = topo.names.get(n.subsystem).cloned().unwrap_or_default();
                self.at(
                    path,
                    v,
                    format!("{role} must be on a shaft node, but `{sub}` is a {what}"),
                    Some("a node reference `<shaft>:<node>`".into()),
                );
                return None;
            }
        }
        Some(n)
    }

    // ---------------------------------------------------------------- the model

    fn model(&mut self, f: &ModelFile) -> Model {
        let name = self.name("name", &f.name);
        let description = f.description.as_ref().map(|d| d.get_ref().clone());

        let materials = self.materials(&f.material);

        // Subsystem names first: node references need them all.
        let mut subsystems = NameSet::new("subsystem");
        for (i, s) in f.shaft.iter().enumerate() {
            self.subsystem_name(&mut subsystems, &k(&ix("shaft", i), "name"), &s.name);
        }
        for (i, b) in f.body.iter().enumerate() {
            self.subsystem_name(&mut subsystems, &k(&ix("body", i), "name"), &b.name);
        }
        let housing_name = f.housing.as_ref().map(|h| match &h.get_ref().name {
            Some(n) => n.clone(),
            None => Spanned::new(h.span(), "housing".to_string()),
        });
        if let Some(n) = &housing_name {
            self.subsystem_name(&mut subsystems, "housing.name", n);
        }

        let mut gear_names = NameSet::new("gear");
        let mut disc_names = NameSet::new("disc");
        let shafts: Vec<Shaft> = f
            .shaft
            .iter()
            .enumerate()
            .map(|(i, s)| self.shaft(i, s, &materials, &mut gear_names, &mut disc_names))
            .collect();
        let shaft_names: Vec<String> = shafts.iter().map(|s| s.name.clone()).collect();
        let bodies: Vec<Body> = f.body.iter().enumerate().map(|(i, b)| self.body(i, b, &shaft_names)).collect();
        let housing =
            f.housing.as_ref().zip(housing_name.as_ref()).map(|(h, n)| self.housing(h, n.get_ref(), &materials));

        let mut topo = Topology { names: Vec::new(), kinds: Vec::new() };
        for s in &shafts {
            topo.names.push(s.name.clone());
            topo.kinds.push(SubKind::Shaft { nodes: s.nodes.len() });
        }
        for b in &bodies {
            topo.names.push(b.name.clone());
            topo.kinds.push(SubKind::Body);
        }
        if let Some(h) = &housing {
            topo.names.push(h.name.clone());
            topo.kinds.push(SubKind::Housing { seats: h.seats.iter().map(|s| s.name.clone()).collect() });
        }

        let springs = self.springs(&f.spring, &topo);
        let masses = self.masses(&f.mass, &topo);
        let bearings = self.bearings(&f.bearing, &topo);
        let meshes = self.meshes(&f.mesh, &shafts);
        let couplings = self.couplings(&f.coupling, &topo);
        let operating = self.operating(f.operating.as_ref(), &topo, &shaft_names);
        let excitations = self.excitations(&f.excitation, &topo, shaft_names.is_empty());
        let unbalances = self.unbalances(&f.unbalance, &topo);
        let analysis = self.analysis(f.analysis.as_ref());

        if topo.names.is_empty() {
            self.at(
                "",
                &f.name,
                "the model has no subsystem",
                Some("at least one [[shaft]], [[body]] or [housing]".into()),
            );
        }

        Model {
            name,
            description,
            materials,
            shafts,
            bodies,
            springs,
            masses,
            bearings,
            meshes,
            couplings,
            excitations,
            unbalances,
            housing,
            operating,
            analysis,
            source: ModelFile::new(""),
            warnings: Vec::new(),
            options: ValidateOptions::default(),
        }
    }

    fn subsystem_name(&mut self, set: &mut NameSet, path: &str, v: &Str) {
        self.name(path, v);
        let name = v.get_ref();
        if name == "ground" {
            self.at(
                path,
                v,
                "`ground` is reserved for the fixed frame and cannot name a subsystem",
                Some("another name".into()),
            );
        } else if name.contains(':') {
            self.at(
                path,
                v,
                format!(
                    "subsystem name `{name}` must not contain `:` (it separates subsystem and node in node references)"
                ),
                Some("a name without `:`".into()),
            );
        }
        self.unique(set, path, v);
    }

    fn materials(&mut self, defs: &[MaterialDef]) -> Vec<Material> {
        let mut names = NameSet::new("material");
        let mut out = Vec::with_capacity(defs.len());
        for (i, m) in defs.iter().enumerate() {
            let p = ix("material", i);
            let name = self.name(&k(&p, "name"), &m.name);
            self.unique(&mut names, &k(&p, "name"), &m.name);
            let density = self.num(&k(&p, "density"), &m.density, Rule::Positive, "density in kg/m^3");
            let e = self.num(&k(&p, "youngs_modulus"), &m.youngs_modulus, Rule::Positive, "modulus in Pa");
            let nu = m.poisson_ratio.as_ref().map(|v| {
                self.num(&k(&p, "poisson_ratio"), v, Rule::Interval(-1.0, false, 0.5, false), "Poisson ratio")
            });
            let g =
                m.shear_modulus.as_ref().map(|v| self.num(&k(&p, "shear_modulus"), v, Rule::Positive, "modulus in Pa"));
            // SPEC-draft decision: when both are given, shear_modulus wins; nu is kept as given.
            let (shear_modulus, poisson_ratio) = match (g, nu) {
                (Some(g), Some(nu)) => (g, nu),
                (Some(g), None) => (g, e / (2.0 * g) - 1.0),
                (None, nu) => {
                    let nu = nu.unwrap_or(0.3);
                    (e / (2.0 * (1.0 + nu)), nu)
                }
            };
            out.push(Material { name, density, youngs_modulus: e, shear_modulus, poisson_ratio });
        }
        out
    }

    // ---------------------------------------------------------------- shafts

    fn shaft(
        &mut self,
        si: usize,
        d: &ShaftDef,
        materials: &[Material],
        gear_names: &mut NameSet,
        disc_names: &mut NameSet,
    ) -> Shaft {
        let p = ix("shaft", si);
        let name = d.name.get_ref().clone();
        let axis = match &d.axis {
            Some(a) => self.array::<2>(&k(&p, "axis"), a, Rule::Finite, "coordinate in m", "[x, y]"),
            None => [0.0, 0.0],
        };
        let nodes_path = k(&p, "nodes");
        let nodes = self.list(&nodes_path, &d.nodes, Rule::Finite, "axial position in m");
        if nodes.len() < 2 {
            self.at(
                &nodes_path,
                &d.nodes,
                format!("shaft `{name}` needs at least 2 nodes, found {}", nodes.len()),
                Some("an array of at least 2 increasing positions in m".into()),
            );
        }
        if nodes.len() > crate::MAX_SHAFT_NODES {
            self.at(
                &nodes_path,
                &d.nodes,
                format!(
                    "shaft `{name}` has {} nodes ({} elements), more than the {} nodes a shaft may have: \
                     its dense matrices would take {:.3e} bytes (6 DOF per node, 4 dense n×n matrices)",
                    nodes.len(),
                    nodes.len() - 1,
                    crate::MAX_SHAFT_NODES,
                    4.0 * (6.0 * nodes.len() as f64).powi(2) * 8.0
                ),
                Some(format!("at most {} node positions", crate::MAX_SHAFT_NODES)),
            );
        }
        for i in 1..nodes.len() {
            let (Some(&a), Some(&b), Some(v)) = (nodes.get(i - 1), nodes.get(i), d.nodes.get_ref().get(i)) else {
                continue;
            };
            if a.is_finite() && b.is_finite() && b <= a {
                self.at(
                    &ix(&nodes_path, i),
                    v,
                    format!(
                        "nodes must be strictly increasing: nodes[{i}] = {b} is not greater than nodes[{}] = {a}",
                        i - 1
                    ),
                    Some(format!("a position greater than {} m", crate::error::exact(a))),
                );
            }
        }
        let shaft_mat = self.opt_material(materials, &p, &d.material);
        let damping = match &d.damping {
            Some(dd) => self.damping(&k(&p, "damping"), dd),
            None => Damping::None,
        };
        let elements = self.sections(&p, d, &name, &nodes, materials, &shaft_mat);
        let n = nodes.len();
        let mut discs = Vec::new();
        for (j, disc) in d.disc.iter().enumerate() {
            let dp = k(&p, &ix("disc", j));
            if let Some(disc) = self.disc(&dp, disc, n, &name, materials, &shaft_mat, disc_names) {
                discs.push(disc);
            }
        }
        let mut gears = Vec::new();
        for (j, g) in d.gear.iter().enumerate() {
            let gp = k(&p, &ix("gear", j));
            self.name(&k(&gp, "name"), &g.name);
            self.unique(gear_names, &k(&gp, "name"), &g.name);
            gears.push(self.gear(&gp, g, n, &name, materials, &shaft_mat));
        }
        Shaft { name, axis, nodes, elements, discs, gears, damping }
    }

    fn damping(&mut self, p: &str, d: &Spanned<DampingDef>) -> Damping {
        let v = d.get_ref();
        let rayleigh = v.alpha.is_some() || v.beta.is_some();
        let families = [rayleigh, v.modal_ratio.is_some(), v.modal_ratios.is_some()];
        let count = families.iter().filter(|&&b| b).count();
        if count == 0 {
            self.at(p, d, "damping table is empty", Some("alpha/beta, modal_ratio or modal_ratios".into()));
            return Damping::None;
        }
        if count > 1 {
            let mut given = Vec::new();
            if rayleigh {
                given.push("alpha/beta (Rayleigh)");
            }
            if v.modal_ratio.is_some() {
                given.push("modal_ratio");
            }
            if v.modal_ratios.is_some() {
                given.push("modal_ratios");
            }
            self.at(
                p,
                d,
                format!("damping families mixed: {} given together", given.join(" and ")),
                Some("exactly one of alpha/beta, modal_ratio or modal_ratios".into()),
            );
            return Damping::None;
        }
        let ratio = Rule::Interval(0.0, true, 1.0, false);
        if rayleigh {
            Damping::Rayleigh {
                alpha: self.opt(p, "alpha", &v.alpha, 0.0, Rule::NonNegative, "coefficient in 1/s"),
                beta: self.opt(p, "beta", &v.beta, 0.0, Rule::NonNegative, "coefficient in s"),
            }
        } else if let Some(z) = &v.modal_ratio {
            Damping::ModalRatio(self.num(&k(p, "modal_ratio"), z, ratio, "damping ratio"))
        } else if let Some(zs) = &v.modal_ratios {
            let path = k(p, "modal_ratios");
            let values = self.list(&path, zs, ratio, "damping ratio");
            if values.is_empty() {
                self.at(&path, zs, "modal_ratios must not be empty", Some("at least one damping ratio".into()));
            }
            Damping::ModalRatios(values)
        } else {
            Damping::None
        }
    }

    /// Expands sections into one element per node interval and checks the coverage.
    fn sections(
        &mut self,
        p: &str,
        d: &ShaftDef,
        shaft: &str,
        nodes: &[f64],
        materials: &[Material],
        shaft_mat: &MatState,
    ) -> Vec<Element> {
        let n = nodes.len();
        let ne = n.saturating_sub(1);
        let mut owner: Vec<Option<usize>> = vec![None; ne];
        let mut elements: Vec<Option<Element>> = vec![None; ne];
        for (j, s) in d.section.iter().enumerate() {
            let sp = k(p, &ix("section", j));
            let from = self.node_index(&k(&sp, "from"), &s.from, n, shaft);
            let to = self.node_index(&k(&sp, "to"), &s.to, n, shaft);
            let outer = self.num(&k(&sp, "outer_diameter"), &s.outer_diameter, Rule::Positive, "length in m");
            let inner = self.opt(&sp, "inner_diameter", &s.inner_diameter, 0.0, Rule::NonNegative, "length in m");
            if let Some(v) = &s.inner_diameter {
                if inner.is_finite() && outer.is_finite() && inner >= 0.0 && outer > 0.0 && inner >= outer {
                    self.at(
                        &k(&sp, "inner_diameter"),
                        v,
                        format!(
                            "inner_diameter must be smaller than outer_diameter ({} >= {})",
                            crate::error::exact(inner),
                            crate::error::exact(outer)
                        ),
                        Some(format!("an inner diameter below {} m", crate::error::exact(outer))),
                    );
                }
            }
            let mat = match self.opt_material(materials, &sp, &s.material).or(shaft_mat) {
                MatState::Known(m) => Some(m),
                MatState::Unknown => None,
                MatState::Absent => {
                    self.at(
                        &k(&sp, "material"),
                        &s.from,
                        format!("section {j} of shaft `{shaft}` has no material"),
                        Some("`material` on the section or on the shaft".into()),
                    );
                    None
                }
            };
            let (Some(from), Some(to)) = (from, to) else {
                continue;
            };
            if to <= from {
                self.at(
                    &k(&sp, "to"),
                    &s.to,
                    format!("to must be greater than from ({to} <= {from})"),
                    Some(format!("a node index in {}..={}", from + 1, ne)),
                );
                continue;
            }
            let mut overlapped: Option<(usize, usize, usize)> = None;
            for e in from..to {
                let (Some(o), Some(slot)) = (owner.get_mut(e), elements.get_mut(e)) else {
                    continue;
                };
                if let Some(prev) = *o {
                    overlapped = Some(match overlapped {
                        Some((p0, a, _)) => (p0, a, e + 1),
                        None => (prev, e, e + 1),
                    });
                } else {
                    *o = Some(j);
                    let length = match (nodes.get(e), nodes.get(e + 1)) {
                        (Some(a), Some(b)) => b - a,
                        _ => 0.0,
                    };
                    *slot = mat.clone().map(|material| Element {
                        length,
                        outer_diameter: outer,
                        inner_diameter: inner,
                        material,
                    });
                }
            }
            if let Some((prev, a, b)) = overlapped {
                self.at(
                    &k(&sp, "from"),
                    &s.from,
                    format!("section {j} overlaps section {prev} between nodes {a} and {b}"),
                    Some("sections that cover each element exactly once".into()),
                );
            }
        }
        // Gaps: maximal runs of uncovered elements.
        if n >= 2 {
            if d.section.is_empty() {
                self.at(
                    &k(p, "section"),
                    &d.name,
                    format!("shaft `{shaft}` has no [[shaft.section]]"),
                    Some(format!("sections covering nodes 0 to {}", n - 1)),
                );
            } else {
                let mut e = 0;
                while e < ne {
                    if owner.get(e).copied().flatten().is_none() {
                        let start = e;
                        while e < ne && owner.get(e).copied().flatten().is_none() {
                            e += 1;
                        }
                        self.at(
                            &k(p, "section"),
                            &d.name,
                            format!("shaft `{shaft}`: no section covers the elements between nodes {start} and {e}"),
                            Some(format!("sections covering nodes 0 to {} without gaps", n - 1)),
                        );
                    } else {
                        e += 1;
                    }
                }
            }
        }
        elements.into_iter().flatten().collect()
    }

    #[allow(clippy::too_many_arguments)]
    fn disc(
        &mut self,
        p: &str,
        d: &DiscDef,
        n: usize,
        shaft: &str,
        materials: &[Material],
        shaft_mat: &MatState,
        names: &mut NameSet,
    ) -> Option<Disc> {
        if let Some(name) = &d.name {
            self.name(&k(p, "name"), name);
            self.unique(names, &k(p, "name"), name);
        }
        let node = self.node_index(&k(p, "node"), &d.node, n, shaft);
        let inertia_keys =
            [("mass", &d.mass), ("polar_inertia", &d.polar_inertia), ("diametral_inertia", &d.diametral_inertia)];
        let has_inertia = inertia_keys.iter().any(|(_, v)| v.is_some());
        let has_geometry =
            d.outer_diameter.is_some() || d.inner_diameter.is_some() || d.width.is_some() || d.material.is_some();
        let (mass, ip, id) = if has_inertia && has_geometry {
            self.at(
                &k(p, "node"),
                &d.node,
                "disc mixes the inertia form (mass, polar_inertia, diametral_inertia) with the geometry form (outer_diameter, inner_diameter, width, material)",
                Some("either the three inertia keys or the geometry keys".into()),
            );
            return None;
        } else if has_inertia {
            for (key, v) in inertia_keys {
                if v.is_none() {
                    self.at(
                        &k(p, key),
                        &d.node,
                        format!("disc needs all three of mass, polar_inertia and diametral_inertia; {key} is missing"),
                        Some(format!("`{key}` in kg or kg m^2")),
                    );
                }
            }
            (
                self.opt(p, "mass", &d.mass, 0.0, Rule::NonNegative, "mass in kg"),
                self.opt(p, "polar_inertia", &d.polar_inertia, 0.0, Rule::NonNegative, "inertia in kg m^2"),
                self.opt(p, "diametral_inertia", &d.diametral_inertia, 0.0, Rule::NonNegative, "inertia in kg m^2"),
            )
        } else if has_geometry {
            let mut ok = true;
            for (key, v) in [("outer_diameter", &d.outer_diameter), ("width", &d.width)] {
                if v.is_none() {
                    ok = false;
                    self.at(
                        &k(p, key),
                        &d.node,
                        format!("disc given by geometry needs {key}"),
                        Some(format!("`{key}`, a positive length in m")),
                    );
                }
            }
            let outer = self.opt(p, "outer_diameter", &d.outer_diameter, 0.0, Rule::Positive, "length in m");
            let inner = self.opt(p, "inner_diameter", &d.inner_diameter, 0.0, Rule::NonNegative, "length in m");
            let width = self.opt(p, "width", &d.width, 0.0, Rule::Positive, "length in m");
            if let Some(v) = &d.inner_diameter {
                if outer > 0.0 && inner >= outer {
                    self.at(
                        &k(p, "inner_diameter"),
                        v,
                        format!(
                            "inner_diameter must be smaller than outer_diameter ({} >= {})",
                            crate::error::exact(inner),
                            crate::error::exact(outer)
                        ),
                        Some(format!("an inner diameter below {} m", crate::error::exact(outer))),
                    );
                }
            }
            let rho = match self.opt_material(materials, p, &d.material).or(shaft_mat) {
                MatState::Known(m) => m.density,
                MatState::Unknown => 0.0,
                MatState::Absent => {
                    self.at(
                        &k(p, "material"),
                        &d.node,
                        "disc given by geometry has no material",
                        Some("`material` on the disc or on the shaft".into()),
                    );
                    0.0
                }
            };
            if !ok {
                return None;
            }
            hollow_cylinder(rho, outer, inner, width)
        } else {
            self.at(
                p,
                &d.node,
                "disc needs either mass, polar_inertia and diametral_inertia, or outer_diameter and width",
                Some("the inertia form or the geometry form".into()),
            );
            return None;
        };
        Some(Disc {
            name: d.name.as_ref().map(|n| n.get_ref().clone()),
            node: node?,
            mass,
            polar_inertia: ip,
            diametral_inertia: id,
        })
    }

    fn gear(
        &mut self,
        p: &str,
        g: &GearDef,
        n: usize,
        shaft: &str,
        materials: &[Material],
        shaft_mat: &MatState,
    ) -> Gear {
        let node = self.node_index(&k(p, "node"), &g.node, n, shaft).unwrap_or(0);
        let teeth = self.int_min(&k(p, "teeth"), &g.teeth, 5, "number of teeth");
        let normal_module = self.num(&k(p, "normal_module"), &g.normal_module, Rule::Positive, "module in m");
        let pressure_angle = self.opt(
            p,
            "pressure_angle",
            &g.pressure_angle,
            20f64.to_radians(),
            Rule::Interval(0.0, false, FRAC_PI_2, false),
            "angle in rad",
        );
        let helix_angle = self.opt(
            p,
            "helix_angle",
            &g.helix_angle,
            0.0,
            Rule::Interval(0.0, true, FRAC_PI_2, false),
            "angle in rad",
        );
        let face_width = self.num(&k(p, "face_width"), &g.face_width, Rule::Positive, "length in m");
        let profile_shift = self.opt(p, "profile_shift", &g.profile_shift, 0.0, Rule::Finite, "coefficient");
        let addendum_coefficient =
            self.opt(p, "addendum_coefficient", &g.addendum_coefficient, 1.0, Rule::Positive, "coefficient");
        let bore_diameter = self.opt(p, "bore_diameter", &g.bore_diameter, 0.0, Rule::NonNegative, "length in m");
        let mat_state = self.opt_material(materials, p, &g.material).or(shaft_mat);
        let material = match &mat_state {
            MatState::Known(m) => Some(m.clone()),
            _ => None,
        };
        let inertia_keys =
            [("mass", &g.mass), ("polar_inertia", &g.polar_inertia), ("diametral_inertia", &g.diametral_inertia)];
        let given = inertia_keys.iter().filter(|(_, v)| v.is_some()).count();
        let pitch = teeth as f64 * normal_module / helix_angle.cos();
        let (mass, polar_inertia, diametral_inertia) = if given == 3 {
            (
                self.opt(p, "mass", &g.mass, 0.0, Rule::NonNegative, "mass in kg"),
                self.opt(p, "polar_inertia", &g.polar_inertia, 0.0, Rule::NonNegative, "inertia in kg m^2"),
                self.opt(p, "diametral_inertia", &g.diametral_inertia, 0.0, Rule::NonNegative, "inertia in kg m^2"),
            )
        } else {
            if given > 0 {
                for (key, v) in inertia_keys {
                    if v.is_none() {
                        self.at(
                            &k(p, key),
                            &g.name,
                            format!("gear `{}` gives some inertia keys but not {key}", g.name.get_ref()),
                            Some("all three of mass, polar_inertia, diametral_inertia, or none".into()),
                        );
                    }
                }
            }
            if let MatState::Absent = mat_state {
                self.at(
                    &k(p, "material"),
                    &g.name,
                    format!("gear `{}` has no material to compute its inertia from", g.name.get_ref()),
                    Some("`material` on the gear or on the shaft, or mass, polar_inertia and diametral_inertia".into()),
                );
            }
            if let Some(v) = &g.bore_diameter {
                if pitch.is_finite() && pitch > 0.0 && bore_diameter >= pitch {
                    self.at(
                        &k(p, "bore_diameter"),
                        v,
                        format!(
                            "bore_diameter must be smaller than the pitch diameter ({} >= {})",
                            crate::error::exact(bore_diameter),
                            crate::error::exact(pitch)
                        ),
                        Some(format!("a bore below {} m", crate::error::exact(pitch))),
                    );
                }
            }
            let rho = material.as_ref().map_or(0.0, |m| m.density);
            hollow_cylinder(rho, pitch, bore_diameter, face_width)
        };
        Gear {
            name: g.name.get_ref().clone(),
            node,
            teeth,
            normal_module,
            pressure_angle,
            helix_angle,
            hand: g.hand.unwrap_or_default(),
            face_width,
            profile_shift,
            addendum_coefficient,
            free_rotating: g.free_rotating.unwrap_or(false),
            bore_diameter,
            material,
            mass,
            polar_inertia,
            diametral_inertia,
        }
    }

    // ---------------------------------------------------------------- other subsystems

    fn body(&mut self, i: usize, b: &BodyDef, shafts: &[String]) -> Body {
        let p = ix("body", i);
        let position = self.array::<3>(&k(&p, "position"), &b.position, Rule::Finite, "coordinate in m", "[x, y, z]");
        let mass = self.num(&k(&p, "mass"), &b.mass, Rule::Positive, "mass in kg");
        let inertia =
            self.array::<3>(&k(&p, "inertia"), &b.inertia, Rule::Positive, "inertia in kg m^2", "[Ix, Iy, Iz]");
        let speed_of = b.speed_of.as_ref().and_then(|s| {
            let idx = shafts.iter().position(|n| n == s.get_ref());
            if idx.is_none() {
                self.unknown_shaft(&k(&p, "speed_of"), s, shafts);
            }
            idx
        });
        Body { name: b.name.get_ref().clone(), position, mass, inertia, speed_of }
    }

    fn unknown_shaft(&mut self, path: &str, v: &Str, shafts: &[String]) {
        let expected = if shafts.is_empty() {
            "a shaft name (no [[shaft]] is defined)".to_string()
        } else {
            format!("a shaft name, {}", one_of(shafts))
        };
        self.at(path, v, format!("unknown shaft `{}`", v.get_ref()), Some(expected));
    }

    fn housing(&mut self, h: &Spanned<HousingDef>, name: &str, materials: &[Material]) -> Housing {
        let d = h.get_ref();
        let p = "housing";
        let source = match (&d.generated, &d.imported) {
            (Some(g), None) => self.generated(g, materials).map(HousingSource::Generated),
            (None, Some(imp)) => Some(HousingSource::Imported(self.imported(imp))),
            (Some(_), Some(imp)) => {
                self.at(
                    "housing.imported",
                    imp,
                    "housing has both `generated` and `imported`",
                    Some("exactly one of generated or imported".into()),
                );
                None
            }
            (None, None) => {
                self.at(
                    p,
                    h,
                    "housing needs `generated` or `imported`",
                    Some("exactly one of generated = { ... } or imported = { ... }".into()),
                );
                None
            }
        };
        let modes = match &d.modes {
            Some(m) => self.int_min("housing.modes", m, 1, "number of modes"),
            None => 100,
        };
        let damping = match &d.damping {
            Some(dd) => self.damping("housing.damping", dd),
            None => Damping::None,
        };
        let mut seat_names = NameSet::new("seat");
        let mut seats = Vec::new();
        for (i, s) in d.seat.iter().enumerate() {
            let sp = ix("housing.seat", i);
            let seat_name = self.name(&k(&sp, "name"), &s.name);
            self.unique(&mut seat_names, &k(&sp, "name"), &s.name);
            let location = match (&s.node, &s.ring) {
                (Some(node), None) => Some(SeatLocation::Node(usize::try_from(*node.get_ref()).unwrap_or(usize::MAX))),
                (None, Some(ring)) => {
                    let r = ring.get_ref();
                    let rp = k(&sp, "ring");
                    Some(SeatLocation::Ring {
                        center: self.array::<3>(
                            &k(&rp, "center"),
                            &r.center,
                            Rule::Finite,
                            "coordinate in m",
                            "[x, y, z]",
                        ),
                        radius: self.num(&k(&rp, "radius"), &r.radius, Rule::Positive, "length in m"),
                    })
                }
                (Some(_), Some(ring)) => {
                    self.at(
                        &k(&sp, "ring"),
                        ring,
                        "seat has both `node` and `ring`",
                        Some("exactly one of node or ring".into()),
                    );
                    None
                }
                (None, None) => {
                    self.at(
                        &sp,
                        &s.name,
                        format!("seat `{seat_name}` needs `node` or `ring`"),
                        Some("exactly one of node or ring".into()),
                    );
                    None
                }
            };
            // Keep the seat (even when invalid) so that seat indices match the file.
            seats.push(Seat { name: seat_name, location: location.unwrap_or(SeatLocation::Node(0)) });
        }
        let mut supports = Vec::new();
        for (i, s) in d.support.iter().enumerate() {
            let sp = ix("housing.support", i);
            let location = match (&s.node, &s.position) {
                (Some(node), None) => {
                    Some(SupportLocation::Node(usize::try_from(*node.get_ref()).unwrap_or(usize::MAX)))
                }
                (None, Some(pos)) => Some(SupportLocation::Position(self.array::<3>(
                    &k(&sp, "position"),
                    pos,
                    Rule::Finite,
                    "coordinate in m",
                    "[x, y, z]",
                ))),
                (Some(_), Some(pos)) => {
                    self.at(
                        &k(&sp, "position"),
                        pos,
                        "support has both `node` and `position`",
                        Some("exactly one of node or position".into()),
                    );
                    None
                }
                (None, None) => {
                    self.report(
                        &sp,
                        h.span(),
                        format!("housing support {i} needs `node` or `position`"),
                        Some("exactly one of node or position".into()),
                    );
                    None
                }
            };
            let (stiffness, damping) = self.spring_values(&sp, &s.stiffness, &s.damping);
            if well_formed(&s.stiffness, 6)
                && well_formed(&s.damping, 6)
                && stiffness.iter().chain(damping.iter()).all(|&x| x == 0.0)
            {
                self.report(
                    &sp,
                    s.stiffness.as_ref().map_or(h.span(), |v| v.span()),
                    format!("housing support {i} has no non-zero stiffness or damping"),
                    Some("at least one non-zero entry in stiffness or damping".into()),
                );
            }
            if let Some(location) = location {
                supports.push(Support { location, stiffness, damping });
            }
        }
        Housing {
            name: name.to_string(),
            source: source.unwrap_or(HousingSource::Imported(ImportedHousing {
                mass: PathBuf::new(),
                stiffness: PathBuf::new(),
                damping: None,
                nodes: PathBuf::new(),
            })),
            modes,
            damping,
            seats,
            supports,
        }
    }

    fn generated(&mut self, g: &Spanned<GeneratedHousingDef>, materials: &[Material]) -> Option<GeneratedHousing> {
        let d = g.get_ref();
        let p = "housing.generated";
        let length = self.num(&k(p, "length"), &d.length, Rule::Positive, "length in m");
        let width = self.num(&k(p, "width"), &d.width, Rule::Positive, "length in m");
        let height = self.num(&k(p, "height"), &d.height, Rule::Positive, "length in m");
        let wall = self.num(&k(p, "wall_thickness"), &d.wall_thickness, Rule::Positive, "length in m");
        let element_size = self.num(&k(p, "element_size"), &d.element_size, Rule::Positive, "length in m");
        let half = 0.5 * length.min(width).min(height);
        if wall > 0.0 && half > 0.0 && wall >= half {
            self.at(
                &k(p, "wall_thickness"),
                &d.wall_thickness,
                format!(
                    "wall_thickness must be less than half of the smallest outer dimension ({} >= {})",
                    crate::error::exact(wall),
                    crate::error::exact(half)
                ),
                Some(format!("a wall thickness below {} m", crate::error::exact(half))),
            );
        }
        let material = self.material(materials, &k(p, "material"), &d.material);
        match material {
            MatState::Known(material) => {
                Some(GeneratedHousing { length, width, height, wall_thickness: wall, element_size, material })
            }
            _ => None,
        }
    }

    fn imported(&mut self, imp: &Spanned<ImportedHousingDef>) -> ImportedHousing {
        let d = imp.get_ref();
        let p = "housing.imported";
        let mut path = |key: &str, v: &Str| -> PathBuf {
            if v.get_ref().trim().is_empty() {
                self.at(&k(p, key), v, format!("{key} must not be empty"), Some("a file path".into()));
            }
            PathBuf::from(v.get_ref())
        };
        ImportedHousing {
            mass: path("mass", &d.mass),
            stiffness: path("stiffness", &d.stiffness),
            damping: d.damping.as_ref().map(|v| path("damping", v)),
            nodes: path("nodes", &d.nodes),
        }
    }

    // ---------------------------------------------------------------- connections

    fn spring_values(
        &mut self,
        p: &str,
        stiffness: &Option<NumArray>,
        damping: &Option<NumArray>,
    ) -> ([f64; 6], [f64; 6]) {
        (
            self.opt_array::<6>(
                p,
                "stiffness",
                stiffness,
                Rule::NonNegative,
                "stiffness in N/m or N m/rad",
                "[kx, ky, kz, krx, kry, krz]",
            ),
            self.opt_array::<6>(
                p,
                "damping",
                damping,
                Rule::NonNegative,
                "damping in N s/m or N m s/rad",
                "[cx, cy, cz, crx, cry, crz]",
            ),
        )
    }

    fn springs(&mut self, defs: &[SpringDef], topo: &Topology) -> Vec<Spring> {
        let mut names = NameSet::new("spring");
        let mut out = Vec::new();
        for (i, s) in defs.iter().enumerate() {
            let p = ix("spring", i);
            if let Some(n) = &s.name {
                self.name(&k(&p, "name"), n);
                self.unique(&mut names, &k(&p, "name"), n);
            }
            let node = self.node_ref(topo, &k(&p, "node"), &s.node);
            let to = match &s.to {
                Some(t) => self.endpoint(topo, &k(&p, "to"), t, true),
                None => Some(Endpoint::Ground),
            };
            let (stiffness, damping) = self.spring_values(&p, &s.stiffness, &s.damping);
            if well_formed(&s.stiffness, 6)
                && well_formed(&s.damping, 6)
                && stiffness.iter().chain(damping.iter()).all(|&x| x == 0.0)
            {
                self.at(
                    &p,
                    &s.node,
                    "spring has no non-zero stiffness or damping",
                    Some("at least one non-zero entry in stiffness or damping".into()),
                );
            }
            let (Some(node), Some(to)) = (node, to) else {
                continue;
            };
            if to == Endpoint::Node(node.clone()) {
                if let Some(t) = &s.to {
                    self.at(
                        &k(&p, "to"),
                        t,
                        format!("spring connects node `{}` to itself", s.node.get_ref()),
                        Some("a different node or `ground`".into()),
                    );
                }
                continue;
            }
            out.push(Spring { name: s.name.as_ref().map(|n| n.get_ref().clone()), node, to, stiffness, damping });
        }
        out
    }

    fn masses(&mut self, defs: &[MassDef], topo: &Topology) -> Vec<PointMass> {
        let mut names = NameSet::new("mass");
        let mut out = Vec::new();
        for (i, m) in defs.iter().enumerate() {
            let p = ix("mass", i);
            if let Some(n) = &m.name {
                self.name(&k(&p, "name"), n);
                self.unique(&mut names, &k(&p, "name"), n);
            }
            let node = self.node_ref(topo, &k(&p, "node"), &m.node);
            let mass = self.opt(&p, "mass", &m.mass, 0.0, Rule::NonNegative, "mass in kg");
            let inertia =
                self.opt_array::<3>(&p, "inertia", &m.inertia, Rule::NonNegative, "inertia in kg m^2", "[Ix, Iy, Iz]");
            if well_formed(&m.inertia, 3) && mass == 0.0 && inertia.iter().all(|&x| x == 0.0) {
                self.at(
                    &p,
                    &m.node,
                    "mass has neither a non-zero mass nor a non-zero inertia",
                    Some("mass > 0 or an inertia entry > 0".into()),
                );
            }
            if let Some(node) = node {
                out.push(PointMass { name: m.name.as_ref().map(|n| n.get_ref().clone()), node, mass, inertia });
            }
        }
        out
    }

    fn bearings(&mut self, defs: &[BearingDef], topo: &Topology) -> Vec<Bearing> {
        let mut names = NameSet::new("bearing");
        let mut out = Vec::new();
        for (i, b) in defs.iter().enumerate() {
            let p = ix("bearing", i);
            let name = self.name(&k(&p, "name"), &b.name);
            self.unique(&mut names, &k(&p, "name"), &b.name);
            let inner = self.shaft_node_ref(topo, &k(&p, "inner"), &b.inner, "the inner race");
            let outer = match &b.outer {
                Some(o) => self.endpoint(topo, &k(&p, "outer"), o, true),
                None => Some(Endpoint::Ground),
            };
            let kind = *b.kind.get_ref();
            self.wrong_kind_keys(&p, b, kind);
            let model = match kind {
                BearingKind::Linear => BearingModel::Linear(self.linear_bearing(&p, b)),
                BearingKind::Rolling => match self.rolling_bearing(&p, b) {
                    Some(r) => BearingModel::Rolling(r),
                    None => continue,
                },
            };
            let (Some(inner), Some(outer)) = (inner, outer) else {
                continue;
            };
            if outer == Endpoint::Node(inner.clone()) {
                if let Some(o) = &b.outer {
                    self.at(
                        &k(&p, "outer"),
                        o,
                        format!("bearing `{name}` connects a node to itself"),
                        Some("a different node or `ground`".into()),
                    );
                }
                continue;
            }
            out.push(Bearing { name, inner, outer, model });
        }
        out
    }

    /// Reports every key that belongs to the other bearing kind.
    fn wrong_kind_keys(&mut self, p: &str, b: &BearingDef, kind: BearingKind) {
        let linear: [(&str, Option<Range<usize>>); 12] = [
            ("kxx", b.kxx.as_ref().map(|v| v.span())),
            ("kyy", b.kyy.as_ref().map(|v| v.span())),
            ("kxy", b.kxy.as_ref().map(|v| v.span())),
            ("kyx", b.kyx.as_ref().map(|v| v.span())),
            ("kzz", b.kzz.as_ref().map(|v| v.span())),
            ("cxx", b.cxx.as_ref().map(|v| v.span())),
            ("cyy", b.cyy.as_ref().map(|v| v.span())),
            ("cxy", b.cxy.as_ref().map(|v| v.span())),
            ("cyx", b.cyx.as_ref().map(|v| v.span())),
            ("czz", b.czz.as_ref().map(|v| v.span())),
            ("krx", b.krx.as_ref().map(|v| v.span())),
            ("kry", b.kry.as_ref().map(|v| v.span())),
        ];
        let rolling: [(&str, Option<Range<usize>>); 13] = [
            ("elements", b.elements.as_ref().map(|v| v.span())),
            ("element", b.element.as_ref().map(|v| v.span())),
            ("contact_stiffness", b.contact_stiffness.as_ref().map(|v| v.span())),
            ("clearance", b.clearance.as_ref().map(|v| v.span())),
            ("diametral_clearance", b.diametral_clearance.as_ref().map(|v| v.span())),
            ("contact_angle", b.contact_angle.as_ref().map(|v| v.span())),
            ("pitch_diameter", b.pitch_diameter.as_ref().map(|v| v.span())),
            ("element_diameter", b.element_diameter.as_ref().map(|v| v.span())),
            ("damping_factor", b.damping_factor.as_ref().map(|v| v.span())),
            ("initial_angle", b.initial_angle.as_ref().map(|v| v.span())),
            ("axial", b.axial.as_ref().map(|v| v.span())),
            ("axial_stiffness", b.axial_stiffness.as_ref().map(|v| v.span())),
            ("axial_clearance", b.axial_clearance.as_ref().map(|v| v.span())),
        ];
        let (wrong, wrong_kind, right_kind, allowed): (&KeySpans, &str, &str, &[&str]) = match kind {
            BearingKind::Linear => (&rolling, "rolling", "linear", LINEAR_BEARING_KEYS),
            BearingKind::Rolling => (&linear, "linear", "rolling", ROLLING_BEARING_KEYS),
        };
        for (key, span) in wrong {
            if let Some(span) = span {
                self.report(
                    &k(p, key),
                    span.clone(),
                    format!("`{key}` is a key of a {wrong_kind} bearing, but this bearing has kind = \"{right_kind}\""),
                    Some(format!("only keys of a {right_kind} bearing: {}", allowed.join(", "))),
                );
            }
        }
    }

    fn linear_bearing(&mut self, p: &str, b: &BearingDef) -> LinearBearing {
        let kn = Rule::NonNegative;
        let any = Rule::Finite;
        let ks = "stiffness in N/m";
        let cs = "damping in N s/m";
        LinearBearing {
            kxx: self.opt(p, "kxx", &b.kxx, 0.0, kn, ks),
            kyy: self.opt(p, "kyy", &b.kyy, 0.0, kn, ks),
            kxy: self.opt(p, "kxy", &b.kxy, 0.0, any, ks),
            kyx: self.opt(p, "kyx", &b.kyx, 0.0, any, ks),
            kzz: self.opt(p, "kzz", &b.kzz, 0.0, kn, ks),
            cxx: self.opt(p, "cxx", &b.cxx, 0.0, kn, cs),
            cyy: self.opt(p, "cyy", &b.cyy, 0.0, kn, cs),
            cxy: self.opt(p, "cxy", &b.cxy, 0.0, any, cs),
            cyx: self.opt(p, "cyx", &b.cyx, 0.0, any, cs),
            czz: self.opt(p, "czz", &b.czz, 0.0, kn, cs),
            krx: self.opt(p, "krx", &b.krx, 0.0, kn, "stiffness in N m/rad"),
            kry: self.opt(p, "kry", &b.kry, 0.0, kn, "stiffness in N m/rad"),
        }
    }

    fn rolling_bearing(&mut self, p: &str, b: &BearingDef) -> Option<RollingBearing> {
        let mut missing = false;
        let required: [(&str, bool); 5] = [
            ("elements", b.elements.is_some()),
            ("element", b.element.is_some()),
            ("contact_stiffness", b.contact_stiffness.is_some()),
            ("pitch_diameter", b.pitch_diameter.is_some()),
            ("element_diameter", b.element_diameter.is_some()),
        ];
        for (key, present) in required {
            if !present {
                missing = true;
                self.at(
                    &k(p, key),
                    &b.kind,
                    format!("rolling bearing `{}` needs `{key}`", b.name.get_ref()),
                    Some(format!("`{key}` in a bearing with kind = \"rolling\"")),
                );
            }
        }
        let elements = match &b.elements {
            Some(e) => self.int_range(
                &k(p, "elements"),
                e,
                3,
                crate::MAX_ROLLING_ELEMENTS as u64,
                "number of rolling elements",
            ),
            None => 0,
        };
        let contact_stiffness =
            self.opt(p, "contact_stiffness", &b.contact_stiffness, 0.0, Rule::Positive, "Hertz constant in N/m^e");
        // `clearance` is the radial gap of each element; catalogues give the diametral play
        // ("radial internal clearance"), twice that. Either may be given, not both.
        let clearance = match (&b.clearance, &b.diametral_clearance) {
            (Some(radial), Some(diametral)) => {
                let first = match self.line_of(&radial.span()) {
                    Some(line) => format!(" (`clearance` is on line {line})"),
                    None => String::new(),
                };
                self.at(
                    &k(p, "diametral_clearance"),
                    diametral,
                    format!(
                        "rolling bearing `{}` gives both `clearance` and `diametral_clearance`{first}",
                        b.name.get_ref()
                    ),
                    Some(
                        "one of them: `clearance`, the radial gap per element, or `diametral_clearance`, the \
                         catalogue's radial internal clearance (twice the gap)"
                            .into(),
                    ),
                );
                0.0
            }
            (None, Some(_)) => {
                let what = "diametral clearance in m";
                0.5 * self.opt(p, "diametral_clearance", &b.diametral_clearance, 0.0, Rule::NonNegative, what)
            }
            _ => self.opt(p, "clearance", &b.clearance, 0.0, Rule::NonNegative, "radial clearance in m"),
        };
        let contact_angle = self.opt(
            p,
            "contact_angle",
            &b.contact_angle,
            0.0,
            Rule::Interval(0.0, true, FRAC_PI_2, false),
            "angle in rad",
        );
        let pitch_diameter = self.opt(p, "pitch_diameter", &b.pitch_diameter, 0.0, Rule::Positive, "length in m");
        let element_diameter = self.opt(p, "element_diameter", &b.element_diameter, 0.0, Rule::Positive, "length in m");
        if let Some(v) = &b.element_diameter {
            if pitch_diameter > 0.0 && element_diameter >= pitch_diameter {
                self.at(
                    &k(p, "element_diameter"),
                    v,
                    format!(
                        "element_diameter must be smaller than pitch_diameter ({} >= {})",
                        crate::error::exact(element_diameter),
                        crate::error::exact(pitch_diameter)
                    ),
                    Some(format!("a diameter below {} m", crate::error::exact(pitch_diameter))),
                );
            }
        }
        let damping_factor = self.opt(p, "damping_factor", &b.damping_factor, 0.0, Rule::NonNegative, "factor in s");
        let initial_angle = self.opt(p, "initial_angle", &b.initial_angle, 0.0, Rule::Finite, "angle in rad");
        let element = b.element.as_ref().map(|e| *e.get_ref());
        let (axial, axial_stiffness, axial_clearance) = self.axial_law(p, b, element, contact_angle);
        if missing {
            return None;
        }
        Some(RollingBearing {
            elements,
            element: *b.element.as_ref()?.get_ref(),
            contact_stiffness,
            clearance,
            contact_angle,
            pitch_diameter,
            element_diameter,
            damping_factor,
            initial_angle,
            axial,
            axial_stiffness,
            axial_clearance,
        })
    }

    /// The rolling bearing's axial law (`axial`, `axial_stiffness`, `axial_clearance`): the
    /// default keeps what contact_angle always meant (0: axially free, > 0: one angular-contact
    /// row); a law that cannot carry what it claims is refused with the reason.
    fn axial_law(
        &mut self,
        p: &str,
        b: &BearingDef,
        element: Option<RollingElement>,
        alpha: f64,
    ) -> (AxialSupport, f64, f64) {
        let name = b.name.get_ref();
        let law = match &b.axial {
            Some(a) => *a.get_ref(),
            None if alpha > 0.0 => AxialSupport::OneSided,
            None => AxialSupport::Free,
        };
        let ribs = law == AxialSupport::Locating && alpha == 0.0 && element == Some(RollingElement::Roller);
        if let Some(a) = &b.axial {
            match law {
                AxialSupport::Free if alpha > 0.0 => self.at(
                    &k(p, "axial"),
                    a,
                    format!(
                        "rolling bearing `{name}` has axial = \"free\" but contact_angle = {} rad: an angular-contact \
                         bearing carries axial load along its contact lines",
                        crate::error::exact(alpha)
                    ),
                    Some("axial = \"one-sided\" or \"locating\", or contact_angle = 0 for a floating bearing".into()),
                ),
                AxialSupport::OneSided | AxialSupport::OneSidedReverse if alpha == 0.0 => self.at(
                    &k(p, "axial"),
                    a,
                    format!(
                        "rolling bearing `{name}` is a one-sided angular-contact bearing but contact_angle = 0: \
                         radial contact lines carry no axial force"
                    ),
                    Some("a contact_angle > 0 (one angular-contact row), or axial = \"locating\"".into()),
                ),
                AxialSupport::Locating if alpha == 0.0 && element == Some(RollingElement::Ball) => self.at(
                    &k(p, "axial"),
                    a,
                    format!(
                        "rolling bearing `{name}` is a locating ball bearing with contact_angle = 0: its contact \
                         lines are then radial, so it has zero axial stiffness at zero axial load and the shaft's \
                         axial position is undetermined"
                    ),
                    Some(
                        "the bearing's free contact angle as contact_angle: alpha0 = arccos(1 - P_d/(2A)), \
                         A = (f_i + f_o - 1) D (P_d the diametral clearance, f_i, f_o the groove radii per ball \
                         diameter, typically 0.52-0.53; about 0.15-0.25 rad for a deep-groove ball bearing with \
                         normal or C3 clearance)"
                            .into(),
                    ),
                ),
                AxialSupport::Locating if ribs && b.axial_stiffness.is_none() => self.at(
                    &k(p, "axial_stiffness"),
                    a,
                    format!(
                        "rolling bearing `{name}` is a locating roller bearing with contact_angle = 0: its ribs \
                         carry the axial load and need `axial_stiffness`"
                    ),
                    Some(
                        "`axial_stiffness` in N/m (the ribs' axial contact stiffness, e.g. 1e8-1e9 N/m) and \
                          optionally `axial_clearance`, the total axial play in m"
                            .into(),
                    ),
                ),
                _ => {}
            }
        }
        let mut stiffness = 0.0;
        let mut clearance = 0.0;
        for (key, value) in [("axial_stiffness", &b.axial_stiffness), ("axial_clearance", &b.axial_clearance)] {
            let Some(v) = value else { continue };
            if ribs {
                if key == "axial_stiffness" {
                    stiffness = self.num(&k(p, key), v, Rule::Positive, "stiffness in N/m");
                } else {
                    clearance = self.num(&k(p, key), v, Rule::NonNegative, "total axial play in m");
                }
            } else {
                self.at(
                    &k(p, key),
                    v,
                    format!(
                        "`{key}` belongs to the rib contacts of a locating roller bearing with contact_angle = 0, \
                         which rolling bearing `{name}` is not"
                    ),
                    Some(
                        "no `axial_stiffness`/`axial_clearance` here (an angular-contact bearing carries axial \
                         load by its contact lines), or axial = \"locating\" on a roller bearing"
                            .into(),
                    ),
                );
            }
        }
        (law, stiffness, clearance)
    }

    fn gear_lookup(&mut self, path: &str, v: &Str, shafts: &[Shaft]) -> Option<GearRef> {
        let name = v.get_ref();
        for (si, s) in shafts.iter().enumerate() {
            if let Some(gi) = s.gears.iter().position(|g| &g.name == name) {
                return Some(GearRef { shaft: si, gear: gi });
            }
        }
        let all: Vec<String> = shafts.iter().flat_map(|s| s.gears.iter().map(|g| g.name.clone())).collect();
        let expected = if all.is_empty() {
            "a gear name (no [[shaft.gear]] is defined)".to_string()
        } else {
            format!("a gear name, {}", one_of(&all))
        };
        self.at(path, v, format!("unknown gear `{name}`"), Some(expected));
        None
    }

    fn meshes(&mut self, defs: &[MeshDef], shafts: &[Shaft]) -> Vec<Mesh> {
        let mut names = NameSet::new("mesh");
        let mut out = Vec::new();
        for (i, m) in defs.iter().enumerate() {
            let p = ix("mesh", i);
            let name = self.name(&k(&p, "name"), &m.name);
            self.unique(&mut names, &k(&p, "name"), &m.name);
            let backlash = self.opt(&p, "backlash", &m.backlash, 0.0, Rule::NonNegative, "length in m");
            let stiffness = match (&m.single_pair_stiffness, &m.mean_stiffness) {
                (Some(v), None) => Some(MeshStiffness::SinglePair(self.num(
                    &k(&p, "single_pair_stiffness"),
                    v,
                    Rule::Positive,
                    "stiffness in N/m",
                ))),
                (None, Some(v)) => {
                    Some(MeshStiffness::Mean(self.num(&k(&p, "mean_stiffness"), v, Rule::Positive, "stiffness in N/m")))
                }
                (Some(_), Some(v)) => {
                    self.at(
                        &k(&p, "mean_stiffness"),
                        v,
                        "give either single_pair_stiffness or mean_stiffness, not both",
                        Some("exactly one of single_pair_stiffness or mean_stiffness".into()),
                    );
                    None
                }
                (None, None) => {
                    self.at(
                        &p,
                        &m.name,
                        format!("mesh `{name}` needs single_pair_stiffness or mean_stiffness"),
                        Some("exactly one of single_pair_stiffness or mean_stiffness".into()),
                    );
                    None
                }
            };
            let stiffness_phase =
                self.opt(&p, "stiffness_phase", &m.stiffness_phase, 0.0, Rule::Finite, "angle in rad");
            let damping = self.opt(&p, "damping", &m.damping, 0.0, Rule::NonNegative, "damping in N s/m");
            let damping_reference = m
                .damping_reference
                .as_ref()
                .map(|v| self.num(&k(&p, "damping_reference"), v, Rule::Positive, "damping in N s/m"));
            let transmission_error = match &m.transmission_error {
                Some(te) => self.transmission_error(&k(&p, "transmission_error"), te),
                None => Vec::new(),
            };
            let driving = self.gear_lookup(&k(&p, "driving"), &m.driving, shafts);
            let driven = self.gear_lookup(&k(&p, "driven"), &m.driven, shafts);
            if m.driving.get_ref() == m.driven.get_ref() {
                self.at(
                    &k(&p, "driven"),
                    &m.driven,
                    format!("mesh `{name}` has the same gear `{}` as driving and driven", m.driven.get_ref()),
                    Some("two different gears".into()),
                );
                continue;
            }
            let (Some(driving), Some(driven)) = (driving, driven) else {
                continue;
            };
            self.mesh_pair(&p, m, &name, driving, driven, shafts);
            let Some(stiffness) = stiffness else {
                continue;
            };
            out.push(Mesh {
                name,
                driving,
                driven,
                backlash,
                stiffness_model: m.stiffness_model.unwrap_or_default(),
                stiffness,
                stiffness_phase,
                damping,
                damping_mode: m.damping_mode.unwrap_or_default(),
                damping_reference,
                transmission_error,
            });
        }
        out
    }

    fn transmission_error(&mut self, p: &str, te: &TransmissionErrorDef) -> Vec<(f64, f64)> {
        let amplitudes = self.list(&k(p, "amplitudes"), &te.amplitudes, Rule::NonNegative, "amplitude in m");
        let phases = match &te.phases {
            Some(ph) => {
                let phases = self.list(&k(p, "phases"), ph, Rule::Finite, "angle in rad");
                if phases.len() != amplitudes.len() {
                    self.at(
                        &k(p, "phases"),
                        ph,
                        format!("transmission_error has {} amplitudes but {} phases", amplitudes.len(), phases.len()),
                        Some(format!("{} phases, one per amplitude", amplitudes.len())),
                    );
                }
                phases
            }
            None => vec![0.0; amplitudes.len()],
        };
        amplitudes.into_iter().zip(phases).collect()
    }

    /// Geometric compatibility of the two gears of a mesh.
    fn mesh_pair(&mut self, p: &str, m: &MeshDef, name: &str, a: GearRef, b: GearRef, shafts: &[Shaft]) {
        let (Some(sa), Some(sb)) = (shafts.get(a.shaft), shafts.get(b.shaft)) else {
            return;
        };
        let (Some(ga), Some(gb)) = (sa.gears.get(a.gear), sb.gears.get(b.gear)) else {
            return;
        };
        let path = k(p, "driven");
        if a.shaft == b.shaft {
            self.at(
                &path,
                &m.driven,
                format!("mesh `{name}` joins gears `{}` and `{}` on the same shaft `{}`", ga.name, gb.name, sa.name),
                Some("gears on two different shafts".into()),
            );
            return;
        }
        let pair = format!("gears `{}` and `{}` of mesh `{name}`", ga.name, gb.name);
        if differs(ga.normal_module, gb.normal_module) {
            self.at(
                &path,
                &m.driven,
                format!(
                    "{pair} have different normal modules ({} m and {} m)",
                    crate::error::exact(ga.normal_module),
                    crate::error::exact(gb.normal_module)
                ),
                Some("gears with equal normal_module".into()),
            );
        }
        if differs(ga.pressure_angle, gb.pressure_angle) {
            self.at(
                &path,
                &m.driven,
                format!(
                    "{pair} have different pressure angles ({} rad and {} rad)",
                    crate::error::exact(ga.pressure_angle),
                    crate::error::exact(gb.pressure_angle)
                ),
                Some("gears with equal pressure_angle".into()),
            );
        }
        if differs(ga.helix_angle, gb.helix_angle) {
            self.at(
                &path,
                &m.driven,
                format!(
                    "{pair} have different helix angles ({} rad and {} rad)",
                    crate::error::exact(ga.helix_angle),
                    crate::error::exact(gb.helix_angle)
                ),
                Some("gears with equal helix_angle".into()),
            );
        } else if ga.helix_angle > 0.0 && ga.hand == gb.hand {
            self.at(
                &path,
                &m.driven,
                format!("{pair} are helical external gears of the same hand"),
                Some("opposite hands (one \"right\", one \"left\")".into()),
            );
        }
        let distance = (sa.axis[0] - sb.axis[0]).hypot(sa.axis[1] - sb.axis[1]);
        if distance.is_finite() && distance <= 0.0 {
            self.at(
                &path,
                &m.driven,
                format!(
                    "shafts `{}` and `{}` of mesh `{name}` share the same axis: the centre distance must be positive",
                    sa.name, sb.name
                ),
                Some("shaft axes at a distance > 0".into()),
            );
        }
    }

    fn couplings(&mut self, defs: &[CouplingDef], topo: &Topology) -> Vec<Coupling> {
        let mut names = NameSet::new("coupling");
        let mut out = Vec::new();
        for (i, c) in defs.iter().enumerate() {
            let p = ix("coupling", i);
            let name = self.name(&k(&p, "name"), &c.name);
            self.unique(&mut names, &k(&p, "name"), &c.name);
            let node = self.shaft_node_ref(topo, &k(&p, "node"), &c.node, "a coupling");
            let torsional_stiffness =
                self.num(&k(&p, "torsional_stiffness"), &c.torsional_stiffness, Rule::Positive, "stiffness in N m/rad");
            let torsional_damping =
                self.opt(&p, "torsional_damping", &c.torsional_damping, 0.0, Rule::NonNegative, "damping in N m s/rad");
            if let Some(node) = node {
                out.push(Coupling { name, node, side: c.side, torsional_stiffness, torsional_damping });
            }
        }
        out
    }

    fn excitations(&mut self, defs: &[ExcitationDef], topo: &Topology, no_shaft: bool) -> Vec<Excitation> {
        let mut names = NameSet::new("excitation");
        let mut out = Vec::new();
        for (i, e) in defs.iter().enumerate() {
            let p = ix("excitation", i);
            if let Some(n) = &e.name {
                self.name(&k(&p, "name"), n);
                self.unique(&mut names, &k(&p, "name"), n);
            }
            let node = self.node_ref(topo, &k(&p, "node"), &e.node);
            let component = NodeDof::from_name(e.component.get_ref());
            if component.is_none() {
                let all: Vec<String> = NodeDof::ALL.iter().map(|d| d.name().to_string()).collect();
                self.at(
                    &k(&p, "component"),
                    &e.component,
                    format!("unknown component `{}`", e.component.get_ref()),
                    Some(format!("a node DOF, {}", one_of(&all))),
                );
            }
            let amplitude =
                self.num(&k(&p, "amplitude"), &e.amplitude, Rule::NonNegative, "force in N or torque in N m");
            let phase = self.opt(&p, "phase", &e.phase, 0.0, Rule::Finite, "angle in rad");
            let frequency = match (&e.frequency_hz, &e.order) {
                (Some(f), None) => Some(ExcitationFrequency::Fixed(self.num(
                    &k(&p, "frequency_hz"),
                    f,
                    Rule::Positive,
                    "frequency in Hz",
                ))),
                (None, Some(o)) => {
                    let order = self.num(&k(&p, "order"), o, Rule::Positive, "multiple of the driving speed");
                    if no_shaft {
                        self.at(
                            &k(&p, "order"),
                            o,
                            "an excitation by order needs a driving shaft, and the model has no [[shaft]]",
                            Some("frequency_hz, or a [[shaft]] to drive".into()),
                        );
                    }
                    Some(ExcitationFrequency::Order(order))
                }
                (Some(_), Some(o)) => {
                    self.at(
                        &k(&p, "order"),
                        o,
                        "give either frequency_hz or order, not both",
                        Some("exactly one of frequency_hz (fixed) or order (follows the speed)".into()),
                    );
                    None
                }
                (None, None) => {
                    self.at(
                        &p,
                        &e.node,
                        "excitation needs frequency_hz or order",
                        Some("exactly one of frequency_hz (fixed) or order (follows the speed)".into()),
                    );
                    None
                }
            };
            if let (Some(node), Some(component), Some(frequency)) = (node, component, frequency) {
                out.push(Excitation {
                    name: e.name.as_ref().map(|n| n.get_ref().clone()),
                    node,
                    component,
                    amplitude,
                    phase,
                    frequency,
                });
            }
        }
        out
    }

    fn unbalances(&mut self, defs: &[UnbalanceDef], topo: &Topology) -> Vec<Unbalance> {
        let mut names = NameSet::new("unbalance");
        let mut out = Vec::new();
        for (i, u) in defs.iter().enumerate() {
            let p = ix("unbalance", i);
            if let Some(n) = &u.name {
                self.name(&k(&p, "name"), n);
                self.unique(&mut names, &k(&p, "name"), n);
            }
            let node = self.shaft_node_ref(topo, &k(&p, "node"), &u.node, "an unbalance");
            let magnitude = self.num(&k(&p, "magnitude"), &u.magnitude, Rule::NonNegative, "unbalance m·e in kg m");
            let phase = self.opt(&p, "phase", &u.phase, 0.0, Rule::Finite, "angle in rad");
            if let Some(node) = node {
                out.push(Unbalance { name: u.name.as_ref().map(|n| n.get_ref().clone()), node, magnitude, phase });
            }
        }
        out
    }

    fn operating(&mut self, d: Option<&OperatingDef>, topo: &Topology, shafts: &[String]) -> Operating {
        let default = OperatingDef::default();
        let d = d.unwrap_or(&default);
        let p = "operating";
        let driving_shaft = match &d.driving_shaft {
            Some(s) => {
                let idx = shafts.iter().position(|n| n == s.get_ref());
                if idx.is_none() {
                    if topo.index(s.get_ref()).is_some() {
                        self.at(
                            &k(p, "driving_shaft"),
                            s,
                            format!("driving_shaft `{}` is not a shaft", s.get_ref()),
                            Some(format!("a shaft name, {}", one_of(shafts))),
                        );
                    } else {
                        self.unknown_shaft(&k(p, "driving_shaft"), s, shafts);
                    }
                }
                idx
            }
            None => (!shafts.is_empty()).then_some(0),
        };
        let speed_rpm = self.opt(p, "speed_rpm", &d.speed_rpm, 0.0, Rule::NonNegative, "speed in rev/min");
        let spin = match &d.spin {
            Some(s) => {
                let v = *s.get_ref();
                if v != 1 && v != -1 {
                    self.at(
                        &k(p, "spin"),
                        s,
                        format!("spin must be 1 or -1, found {v}"),
                        Some("1 (counter-clockwise about +z) or -1".into()),
                    );
                }
                if v < 0 {
                    -1.0
                } else {
                    1.0
                }
            }
            None => 1.0,
        };
        let load_twist = self.opt(p, "load_twist", &d.load_twist, 0.0, Rule::NonNegative, "angle in rad");
        Operating { driving_shaft, speed_rpm, spin, load_twist }
    }

    fn analysis(&mut self, d: Option<&AnalysisDef>) -> Analysis {
        let default = AnalysisDef::default();
        let d = d.unwrap_or(&default);
        let p = "analysis";
        Analysis {
            modes: match &d.modes {
                Some(m) => self.int_min(&k(p, "modes"), m, 1, "number of modes"),
                None => 30,
            },
            t_end: self.opt(p, "t_end", &d.t_end, 0.1, Rule::Positive, "time in s"),
            rtol: self.opt(p, "rtol", &d.rtol, 1e-8, Rule::Interval(0.0, false, 1.0, false), "relative tolerance"),
            atol: self.opt(p, "atol", &d.atol, 1e-12, Rule::Positive, "absolute tolerance"),
        }
    }

    /// Reports gear-train loops whose tooth counts contradict each other (SPEC §3).
    fn speeds(&mut self, model: &Model) {
        let (_, conflicts) = crate::speeds::propagate(model);
        for c in conflicts {
            let Some(def) = model.source.mesh.get(c.mesh) else {
                continue;
            };
            self.at(
                &k(&ix("mesh", c.mesh), "driven"),
                &def.driven,
                format!(
                    "inconsistent gear train: mesh `{}` requires `{}` to turn at {:.6} times the driving speed, but another path of meshes gives {:.6}",
                    def.name.get_ref(),
                    c.rotor,
                    c.imposed,
                    c.existing
                ),
                Some("tooth counts that give every shaft one speed around each loop of meshes".into()),
            );
        }
    }
}

/// An optional fixed-length array that is absent or has the right length (a wrong length is
/// reported once, by `array`, and must not cascade into "all values are zero").
fn well_formed(v: &Option<NumArray>, len: usize) -> bool {
    v.as_ref().is_none_or(|v| v.get_ref().len() == len)
}

/// Mass, polar and diametral inertia of a hollow cylinder (schema: discs and gears):
/// `m = ρ π/4 (d_o² − d_i²) w`, `I_p = m/8 (d_o² + d_i²)`, `I_d = I_p/2 + m w²/12`.
pub(crate) fn hollow_cylinder(rho: f64, outer: f64, inner: f64, width: f64) -> (f64, f64, f64) {
    let m = rho * PI / 4.0 * (outer * outer - inner * inner) * width;
    let ip = m / 8.0 * (outer * outer + inner * inner);
    let id = ip / 2.0 + m * width * width / 12.0;
    (m, ip, id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hollow_cylinder_matches_the_closed_forms() {
        // Solid disc: m = rho pi r^2 w, Ip = m r^2 / 2, Id = m r^2 / 4 + m w^2 / 12.
        let (m, ip, id) = hollow_cylinder(1000.0, 0.2, 0.0, 0.05);
        let mass = 1000.0 * PI * 0.01 * 0.05;
        assert!((m - mass).abs() < 1e-12);
        assert!((ip - mass * 0.01 / 2.0).abs() < 1e-15);
        assert!((id - (mass * 0.01 / 4.0 + mass * 0.0025 / 12.0)).abs() < 1e-15);
    }

    #[test]
    fn path_helpers() {
        assert_eq!(last_key("shaft[0].section[1].outer_diameter"), "outer_diameter");
        assert_eq!(last_key("shaft[0].nodes[2]"), "nodes");
        assert_eq!(last_segment("shaft[0].nodes[2]"), "nodes[2]");
        assert_eq!(last_key("name"), "name");
    }
}
