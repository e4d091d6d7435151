//! The configuration reference (`docs/config.md`), made from the config types themselves: each
//! key's doc comment, its default and the values an enum takes, read off the config's JSON
//! Schema (schemars, from the same doc comments and `Default` impls serde uses). Sections and
//! keys come in the order the config file writes them. `geonav config docs` prints it; a test
//! fails when the file in the repository differs.

use std::fmt::Write as _;

use serde_json::{Map, Value};

use super::Config;

/// What the reference says before the sections.
const INTRO: &str = "# Configuration

This file is generated from the config types' doc comments and defaults by `geonav config docs
--out docs/config.md`; edit the doc comments in `common/src/config/`, not this file.

One TOML file (`--config FILE`), every key optional; the defaults reproduce the paper's
setting. Unknown keys and out-of-range values are errors that name the key. Any key can be
overridden on the command line with `--set section.key=value` (values are TOML: `--set
task.max_km=80`, `--set reward.mode='\"sparse\"'`, `--set
'map.regions.E={lon=[100.0,105.0],lat=[-25.0,-20.0]}'`). Layers, each over the one before:
the defaults, a preset (`geonav run --preset NAME`, `configs/presets/`), the `--config` file,
then the `--set` overrides. `configs/tuned.toml` is geonav's tuned training setting, and the
presets start from it. `geonav config show` prints the resolved config of any layers.
";

/// The reference as markdown.
pub fn markdown() -> String {
    let schema = serde_json::to_value(schemars::schema_for!(Config)).unwrap_or(Value::Null);
    let defs = schema.get("$defs").and_then(Value::as_object).cloned().unwrap_or_default();
    let order = KeyOrder::of(&Config::default().to_toml());
    let mut out = String::from(INTRO);
    let Some(sections) = schema.get("properties").and_then(Value::as_object) else { return out };
    for section in order.children("") {
        if let Some(prop) = sections.get(&section) {
            write_table(&mut out, &section, prop, &defs, &order);
        }
    }
    out
}

/// The order of tables and keys in the config as TOML writes it (the types' field order).
struct KeyOrder {
    /// Dotted paths, `td3`, `td3.learning_rate`, ..., in the order they appear.
    paths: Vec<String>,
}

impl KeyOrder {
    fn of(toml_text: &str) -> Self {
        let mut paths = Vec::new();
        let mut table = String::new();
        for line in toml_text.lines() {
            let line = line.trim();
            if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                table = name.to_string();
                let mut prefix = String::new();
                for part in name.split('.') {
                    prefix = if prefix.is_empty() { part.to_string() } else { format!("{prefix}.{part}") };
                    if !paths.contains(&prefix) {
                        paths.push(prefix.clone());
                    }
                }
            } else if let Some((key, _)) = line.split_once(" = ") {
                let path = if table.is_empty() { key.to_string() } else { format!("{table}.{key}") };
                if !paths.contains(&path) {
                    paths.push(path);
                }
            }
        }
        Self { paths }
    }

    /// The direct children of `parent` ("" for the top), in order.
    fn children(&self, parent: &str) -> Vec<String> {
        self.paths
            .iter()
            .filter_map(|p| {
                let rest = if parent.is_empty() { Some(p.as_str()) } else { p.strip_prefix(parent)?.strip_prefix('.') };
                rest.filter(|r| !r.contains('.')).map(str::to_string)
            })
            .collect()
    }

    /// Where `name` stands among `parent`'s children (unlisted names last, by name).
    fn rank(&self, parent: &str, name: &str) -> usize {
        self.children(parent).iter().position(|c| c == name).unwrap_or(usize::MAX)
    }
}

/// The schema `v` stands for: its `$ref` resolved, and an `Option`'s non-null branch.
fn resolve<'a>(v: &'a Value, defs: &'a Map<String, Value>) -> &'a Value {
    if let Some(name) = v.get("$ref").and_then(Value::as_str).and_then(|r| r.strip_prefix("#/$defs/")) {
        return defs.get(name).map_or(v, |d| resolve(d, defs));
    }
    for key in ["anyOf", "allOf"] {
        if let Some(branches) = v.get(key).and_then(Value::as_array) {
            let non_null: Vec<&Value> = branches.iter().filter(|b| b.get("type").and_then(Value::as_str) != Some("null")).collect();
            if let [one] = non_null.as_slice() {
                return resolve(one, defs);
            }
        }
    }
    v
}

/// Whether a property is a table of its own keys (a nested section with defaults of its own,
/// like `[transport.zenoh]`), not a value written whole (a `{ lon = ..., lat = ... }` rectangle).
fn is_table(v: &Value) -> bool {
    v.get("properties").and_then(Value::as_object).is_some_and(|p| !p.is_empty() && p.values().all(|x| x.get("default").is_some()))
}

/// One section (`[td3]`) and, after it, its nested sections (`[transport.zenoh]`).
fn write_table(out: &mut String, path: &str, prop: &Value, defs: &Map<String, Value>, order: &KeyOrder) {
    let table = resolve(prop, defs);
    let Some(props) = table.get("properties").and_then(Value::as_object) else { return };
    let _ = writeln!(out, "\n## `[{path}]`\n");
    // What the section is for: the parent's doc comment on the field, else the type's own (but
    // not one that only repeats the section's name).
    let own = table.get("description").and_then(Value::as_str).filter(|d| !d.trim_start().starts_with("`["));
    if let Some(d) = prop.get("description").and_then(Value::as_str).or(own) {
        let _ = writeln!(out, "{}\n", one_paragraph(d));
    }
    let _ = writeln!(out, "| key | default | meaning |\n|---|---|---|");
    let mut keys: Vec<&String> = props.keys().collect();
    keys.sort_by_key(|k| (order.rank(path, k), (*k).clone()));
    let mut nested = Vec::new();
    for key in keys {
        let p = &props[key];
        let resolved = resolve(p, defs);
        if is_table(resolved) {
            nested.push(key);
            continue;
        }
        let default = p.get("default").or_else(|| table.get("default").and_then(|d| d.get(key)));
        let meaning = p.get("description").or_else(|| resolved.get("description")).and_then(Value::as_str).unwrap_or("");
        let mut cell = one_paragraph(meaning);
        if let Some(values) = enum_values(resolved) {
            if !cell.is_empty() {
                cell.push(' ');
            }
            cell.push_str(&format!("Values: {}.", values.join("; ")));
        }
        let _ = writeln!(out, "| `{key}` | {} | {} |", default.map_or("none".to_string(), toml_text), cell.replace('|', "\\|"));
    }
    for key in nested {
        write_table(out, &format!("{path}.{key}"), &props[key], defs, order);
    }
}

/// The values an enum takes, each with its doc comment: `` `"heading"`: the paper's ``.
fn enum_values(v: &Value) -> Option<Vec<String>> {
    if let Some(list) = v.get("enum").and_then(Value::as_array) {
        return Some(list.iter().map(|x| format!("`{x}`")).collect());
    }
    let branches = v.get("oneOf").and_then(Value::as_array)?;
    let values: Vec<String> = branches
        .iter()
        .filter_map(|b| {
            let name = b.get("const").or_else(|| b.get("enum").and_then(|e| e.get(0)))?;
            Some(match b.get("description").and_then(Value::as_str) {
                Some(d) => format!("`{name}`: {}", one_paragraph(d).trim_end_matches('.')),
                None => format!("`{name}`"),
            })
        })
        .collect();
    (!values.is_empty()).then_some(values)
}

/// A doc comment's lines joined into one line (a table cell).
fn one_paragraph(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A default as the TOML a config file would hold.
fn toml_text(v: &Value) -> String {
    let text = match v {
        Value::Null => return "none".into(),
        Value::Object(m) if m.is_empty() => "{}".into(),
        _ => match toml::Value::try_from(v) {
            Ok(t) => t.to_string(),
            Err(_) => v.to_string(),
        },
    };
    format!("`{}`", text.replace('|', "\\|"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_lists_every_section_and_key_with_its_default() {
        let md = markdown();
        for section in ["[td3]", "[train]", "[field]", "[map]", "[transport.zenoh]", "[transport.zenoh.security]", "[dqn]"] {
            assert!(md.contains(&format!("## `{section}`")), "{section} missing");
        }
        assert!(md.contains("| `learning_rate` | `0.0003` |"), "td3.learning_rate's default");
        assert!(md.contains("`\"heading\"`"), "motion.yaw_reference's values");
        let td3 = md.find("## `[td3]`").unwrap();
        assert!(md[td3..].find("`learning_rate`") < md[td3..].find("`batch_size`"), "keys in the types' order");
    }
}
