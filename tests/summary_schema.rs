//! Every command's summary.json follows one layout: each is validated against
//! docs/summary.schema.json (with the small validator below for the subset of JSON Schema the
//! schema uses, so the test needs neither Python nor a schema crate), its model.toml hashes to
//! its model_hash, and every numeric key and every table column has a unit.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn gearvib(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib");
    assert!(out.status.success(), "gearvib {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// `value` against `schema` (type, enum, required, properties, additionalProperties, items,
/// minLength); the first violation with its JSON path.
fn validate(value: &Value, schema: &Value, path: &str) -> Result<(), String> {
    let fail = |why: String| Err(format!("{path}: {why}"));
    if let Some(t) = schema.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => return fail(format!("bad type in schema: {t}")),
        };
        let ok = types.iter().any(|t| match *t {
            "object" => value.is_object(),
            "array" => value.is_array(),
            "string" => value.is_string(),
            "integer" => value.is_u64() || value.is_i64(),
            "number" => value.is_number(),
            "boolean" => value.is_boolean(),
            "null" => value.is_null(),
            _ => false,
        });
        if !ok {
            return fail(format!("{value} is not of type {t}"));
        }
    }
    if let Some(Value::Array(options)) = schema.get("enum") {
        if !options.contains(value) {
            return fail(format!("{value} is not one of {options:?}"));
        }
    }
    if let (Some(n), Value::String(s)) = (schema.get("minLength").and_then(Value::as_u64), value) {
        if (s.chars().count() as u64) < n {
            return fail(format!("{s:?} is shorter than {n}"));
        }
    }
    if let Value::Object(m) = value {
        for r in schema.get("required").and_then(Value::as_array).into_iter().flatten() {
            let key = r.as_str().unwrap_or_default();
            if !m.contains_key(key) {
                return fail(format!("required key `{key}` is missing"));
            }
        }
        let properties = schema.get("properties").and_then(Value::as_object);
        for (k, v) in m {
            match properties.and_then(|p| p.get(k)) {
                Some(s) => validate(v, s, &format!("{path}.{k}"))?,
                None => match schema.get("additionalProperties") {
                    Some(Value::Bool(false)) => return fail(format!("key `{k}` is not in the schema")),
                    Some(s @ Value::Object(_)) => validate(v, s, &format!("{path}.{k}"))?,
                    _ => {}
                },
            }
        }
    }
    if let (Value::Array(a), Some(items)) = (value, schema.get("items")) {
        for (i, v) in a.iter().enumerate() {
            validate(v, items, &format!("{path}[{i}]"))?;
        }
    }
    Ok(())
}

/// Every key of `v` (recursively) whose value is a number or an array of numbers.
fn numeric_keys(v: &Value, out: &mut Vec<String>) {
    fn numeric(v: &Value) -> bool {
        match v {
            Value::Number(_) => true,
            Value::Array(a) => !a.is_empty() && a.iter().all(|x| x.is_null() || numeric(x)) && a.iter().any(numeric),
            _ => false,
        }
    }
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if numeric(x) {
                    out.push(k.clone());
                } else {
                    numeric_keys(x, out);
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|x| numeric_keys(x, out)),
        _ => {}
    }
}

fn summaries(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            summaries(&p, out);
        } else if p.file_name().is_some_and(|n| n == "summary.json") {
            out.push(p);
        }
    }
}

#[test]
fn every_command_writes_one_summary_layout() {
    let root = std::env::temp_dir().join(format!("gearvib-summary-schema-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let out = |name: &str| root.join(name).display().to_string();
    let cache = root.join("cache").display().to_string();
    let ks = example("kahraman-singh.toml");
    let housing = example("shafts-in-housing.toml");
    let runs: Vec<Vec<String>> = vec![
        vec!["check".into(), ks.clone(), "--out".into(), out("check")],
        vec!["modes".into(), ks.clone(), "--out".into(), out("modes")],
        vec![
            "modes".into(),
            housing.clone(),
            "--uncoupled".into(),
            "--cache".into(),
            cache.clone(),
            "--out".into(),
            out("modes-uncoupled"),
        ],
        vec!["campbell".into(), ks.clone(), "--rpm".into(), "500:1000:3".into(), "--out".into(), out("campbell")],
        vec!["response".into(), ks.clone(), "--rpm".into(), "500:1000:3".into(), "--out".into(), out("response")],
        vec![
            "simulate".into(),
            ks.clone(),
            "--t-end".into(),
            "0.002".into(),
            "--analysis".into(),
            "--lyapunov".into(),
            "--lyapunov-periods".into(),
            "10".into(),
            "--set".into(),
            "mesh.G.backlash=1e-4".into(),
            "--out".into(),
            out("simulate"),
        ],
        vec!["condense".into(), ks.clone(), "--out".into(), out("condense")],
        vec![
            "sweep".into(),
            ks.clone(),
            "--param".into(),
            "rpm".into(),
            "--from".into(),
            "700".into(),
            "--to".into(),
            "900".into(),
            "--steps".into(),
            "3".into(),
            "--transient".into(),
            "20".into(),
            "--record".into(),
            "20".into(),
            "--max-period".into(),
            "4".into(),
            "--out".into(),
            out("sweep"),
        ],
        vec!["stiffness".into(), ks.clone(), "--out".into(), out("stiffness")],
        vec!["stiffness".into(), "--out".into(), out("stiffness-relative")],
        vec![
            "housing".into(),
            "modes".into(),
            "--modes".into(),
            "6".into(),
            "--cache".into(),
            cache.clone(),
            "--out".into(),
            out("housing-modes"),
        ],
        vec!["housing".into(), "export".into(), "--out".into(), out("housing-export")],
        vec![
            "map".into(),
            ks.clone(),
            "--x".into(),
            "rpm:700:900:2".into(),
            "--y".into(),
            "mesh.G.damping:300:400:2".into(),
            "--transient".into(),
            "20".into(),
            "--record".into(),
            "20".into(),
            "--max-period".into(),
            "4".into(),
            "--out".into(),
            out("map"),
        ],
        // A shard of a sweep (its folder is a sweep folder of its points) and the merge of the
        // shards, whose summary is a sweep's (issue 11).
        vec![
            "sweep".into(),
            ks.clone(),
            "--param".into(),
            "rpm".into(),
            "--from".into(),
            "700".into(),
            "--to".into(),
            "900".into(),
            "--steps".into(),
            "3".into(),
            "--direction".into(),
            "both".into(),
            "--transient".into(),
            "20".into(),
            "--record".into(),
            "20".into(),
            "--max-period".into(),
            "4".into(),
            "--shard".into(),
            "1/1".into(),
            "--out".into(),
            out("sharded"),
        ],
        vec!["merge".into(), out("sharded")],
        vec![
            "cascade".into(),
            example("ks-cascade.toml"),
            "--param".into(),
            "rpm".into(),
            "--from".into(),
            "2800".into(),
            "--to".into(),
            "2858".into(),
            "--doublings".into(),
            "1".into(),
            "--out".into(),
            out("cascade"),
        ],
        vec![
            "demo".into(),
            "--quick".into(),
            "--t-end".into(),
            "0.002".into(),
            "--damping-t-end".into(),
            "0.002".into(),
            "--cache".into(),
            cache,
            "--out".into(),
            out("demo"),
        ],
    ];
    for args in &runs {
        gearvib(&args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    let schema_path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/summary.schema.json");
    let schema: Value = serde_json::from_str(&std::fs::read_to_string(schema_path).unwrap()).unwrap();
    let mut found = Vec::new();
    summaries(&root, &mut found);
    let mut commands = std::collections::BTreeSet::new();
    let mut problems = Vec::new();
    for path in &found {
        let s: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let dir = path.parent().unwrap();
        let at = path.strip_prefix(&root).unwrap().display().to_string();
        if let Err(e) = validate(&s, &schema, "$") {
            problems.push(format!("{at}: {e}"));
        }
        commands.insert(s["command"].as_str().unwrap_or_default().to_string());
        // The copy of the model hashes to model_hash (b3sum model.toml), and is a valid model.
        if let Some(hash) = s["model_hash"].as_str() {
            let text = std::fs::read_to_string(dir.join("model.toml")).unwrap();
            if blake3::hash(text.as_bytes()).to_hex().as_str() != hash {
                problems.push(format!("{at}: model.toml does not hash to model_hash"));
            }
            let model = s["model"].as_str().unwrap();
            assert!(model.starts_with('/') || model.starts_with("<built-in: "), "{at}: model {model}");
        }
        let mut keys = Vec::new();
        numeric_keys(&s["settings"], &mut keys);
        numeric_keys(&s["results"], &mut keys);
        for k in keys {
            if s["units"].get(&k).is_none() {
                problems.push(format!("{at}: numeric key `{k}` has no unit"));
            }
        }
        for (file, entry) in s["files"].as_object().unwrap() {
            if !dir.join(file).is_file() {
                problems.push(format!("{at}: lists {file}, which is not in the folder"));
            }
            // An NPY file says what it holds: named columns, or the layout of its rows and
            // columns (issue 10: "NPY files with a documented column list").
            if file.ends_with(".npy") && entry.get("columns").is_none() && entry.get("layout").is_none() {
                problems.push(format!("{at}: {file} has neither columns nor a layout"));
            }
            if let (Some(c), Some(u)) = (entry["columns"].as_array(), entry["units"].as_array()) {
                for (c, u) in c.iter().zip(u) {
                    if u.is_null() {
                        problems.push(format!("{at}: column `{c}` of {file} has no unit"));
                    }
                }
            }
        }
        // Every table of the folder is listed.
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let name = e.file_name().into_string().unwrap();
            if (name.ends_with(".csv") || name.ends_with(".npy")) && s["files"].get(&name).is_none() {
                problems.push(format!("{at}: {name} is not listed in files"));
            }
        }
    }
    problems.sort();
    problems.dedup();
    assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
    let expected = [
        "campbell",
        "cascade",
        "check",
        "condense",
        "demo",
        "housing export",
        "housing modes",
        "map",
        "modes",
        "response",
        "simulate",
        "stiffness",
        "sweep",
    ];
    assert_eq!(commands.iter().map(String::as_str).collect::<Vec<_>>(), expected);
    // --set is applied in the copy and recorded in the settings.
    let sim: Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("simulate/summary.json")).unwrap()).unwrap();
    assert_eq!(sim["settings"]["sets"][0], "mesh.G.backlash=1e-4");
    let copy = std::fs::read_to_string(root.join("simulate/model.toml")).unwrap();
    assert_eq!(sim["results"]["meshes"][0]["backlash_m"], 1e-4);
    assert!(copy.contains("1e-4") || copy.contains("0.0001"), "{copy}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn the_validator_refuses_what_the_schema_forbids() {
    // The validator must be able to fail, or the test above proves nothing.
    let schema: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/summary.schema.json")).unwrap(),
    )
    .unwrap();
    let good = serde_json::json!({
        "command": "simulate", "gearvib_version": "0.1.0", "model": "/m.toml", "model_name": "m",
        "model_hash": "0".repeat(64), "model_copy": "model.toml",
        "settings": {"options": {}, "sets": []}, "results": {}, "units": {"t_end": "s"},
        "files": {"a.csv": {"columns": ["t_s"], "units": ["s"]}}
    });
    validate(&good, &schema, "$").unwrap();
    let broken = |f: &dyn Fn(&mut Value)| {
        let mut v = good.clone();
        f(&mut v);
        validate(&v, &schema, "$").unwrap_err()
    };
    assert!(broken(&|v| v["command"] = "fly".into()).contains("command"));
    assert!(broken(&|v| v.as_object_mut().unwrap().remove("model_hash").map(drop).unwrap()).contains("model_hash"));
    assert!(broken(&|v| v["model_hash"] = "abc".into()).contains("shorter"));
    assert!(broken(&|v| v["extra"] = 1.into()).contains("extra"));
    assert!(broken(&|v| v["units"]["x"] = 1.into()).contains("units.x"));
    assert!(broken(&|v| v["files"]["a.csv"]["shape"] = serde_json::json!([1.5])).contains("shape"));
    assert!(broken(&|v| v["settings"].as_object_mut().unwrap().clear()).contains("options"));
}

/// The former spellings `--load` and `--count` still work, as hidden aliases of `--load-twist`
/// and `--modes`: the same run either way, and the help lists only the new names.
#[test]
fn former_option_spellings_are_hidden_aliases() {
    let root = std::env::temp_dir().join(format!("gearvib-aliases-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let ks = example("kahraman-singh.toml");
    let run = |args: &[&str], name: &str| -> (Value, String) {
        let dir = root.join(name);
        let mut all: Vec<&str> = args.to_vec();
        let d = dir.display().to_string();
        all.extend(["--out", &d]);
        gearvib(&all);
        let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        let table = ["time_courses.csv", "modes.csv"].iter().find_map(|f| std::fs::read_to_string(dir.join(f)).ok());
        (s, table.unwrap())
    };
    let (old, old_table) = run(&["simulate", &ks, "--t-end", "0.001", "--load", "0.2"], "old-load");
    let (new, new_table) = run(&["simulate", &ks, "--t-end", "0.001", "--load-twist", "0.2"], "new-load");
    assert_eq!(old["settings"]["load_twist"], 0.2);
    assert_eq!(old["settings"]["options"], {
        let mut o = new["settings"]["options"].clone();
        o["out"] = old["settings"]["options"]["out"].clone();
        o
    });
    assert_eq!(old_table, new_table);
    let (old, old_table) = run(&["modes", &ks, "--count", "2"], "old-count");
    let (new, new_table) = run(&["modes", &ks, "--modes", "2"], "new-count");
    assert_eq!(old["settings"]["options"]["modes"], 2);
    assert_eq!(old["results"], new["results"]);
    assert_eq!(old_table, new_table);
    for (command, old, new) in [("simulate", "--load", "--load-twist"), ("modes", "--count", "--modes")] {
        let out = Command::new(env!("CARGO_BIN_EXE_gearvib")).args([command, "--help"]).output().unwrap();
        let help = String::from_utf8_lossy(&out.stdout);
        let listed = |flag: &str| help.lines().any(|l| l.trim_start().starts_with(&format!("{flag} ")));
        assert!(listed(new) && !listed(old), "{command} --help:\n{help}");
    }
    std::fs::remove_dir_all(&root).unwrap();
}

/// Without --out every command that writes a folder writes `gearvib-out/<command>` (issue 10:
/// one default everywhere) — `modes` and `housing modes` too — and the folder follows the one
/// schema; `check`, a validation command, writes only when --out is given (docs/results.md).
#[test]
fn commands_without_out_write_gearvib_out_command() {
    let cwd = std::env::temp_dir().join(format!("gearvib-default-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cwd);
    std::fs::create_dir_all(&cwd).unwrap();
    let cache = cwd.join("cache").display().to_string();
    let ks = example("kahraman-singh.toml");
    let runs: [&[&str]; 4] = [
        &["modes", &ks, "--modes", "2"],
        &["housing", "modes", "--modes", "6", "--cache", &cache],
        &["simulate", &ks, "--t-end", "0.001"],
        &["check", &ks],
    ];
    for args in runs {
        let out = Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).current_dir(&cwd).output().unwrap();
        assert!(out.status.success(), "gearvib {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let schema: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/summary.schema.json")).unwrap(),
    )
    .unwrap();
    for (folder, command) in [("modes", "modes"), ("housing-modes", "housing modes"), ("simulate", "simulate")] {
        let path = cwd.join("gearvib-out").join(folder).join("summary.json");
        let s: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!("{}: {e}", path.display());
        }))
        .unwrap();
        assert_eq!(s["command"], command);
        validate(&s, &schema, folder).unwrap();
        assert!(path.with_file_name("modes.csv").is_file() || folder == "simulate", "{folder}: modes.csv");
    }
    assert!(cwd.join("gearvib-out/modes/model.toml").is_file());
    assert!(!cwd.join("gearvib-out/check").exists(), "check wrote a folder without --out");
    std::fs::remove_dir_all(&cwd).unwrap();
}
