//! `include/dualctl.h` is what cbindgen generates from the crate's modules
//! (`src/*.rs`, reached from `src/lib.rs`) and the core's counters struct
//! (`crates/core/src/counters.rs`) with `cbindgen.toml`: the header is
//! stable and generated. With `DUALCTL_BLESS_HEADER=1` (what
//! `scripts/header.sh` sets) the test rewrites the header instead of
//! failing.

use std::path::Path;

#[test]
fn the_checked_in_header_is_the_generated_one() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .with_src(dir.join("../core/src/counters.rs"))
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let header = dir.join("../../include/dualctl.h");
    let current = std::fs::read(&header).unwrap_or_default();
    if std::env::var_os("DUALCTL_BLESS_HEADER").is_some_and(|v| v == "1") {
        if current != generated {
            let tmp = header.with_extension("h.tmp");
            std::fs::write(&tmp, &generated).expect("write the header");
            std::fs::rename(&tmp, &header).expect("rename the header");
            eprintln!("include/dualctl.h regenerated");
        }
        return;
    }
    assert!(
        current == generated,
        "include/dualctl.h differs from what cbindgen generates from crates/ffi/src and crates/core/src/counters.rs: run scripts/header.sh"
    );
}

/// The C config struct is checked against the schema: each field but
/// `size` and `kind` names, in its comment, the scenario key it sets, that
/// key exists in the schema (`dualctl_study::config::schema`), and the
/// field is named as the key (`period` sets `controller.period`,
/// `robot_r` sets `robot.r`); the
/// struct restates no default or range (they are the key's).
#[test]
fn the_c_config_fields_are_scenario_keys() {
    let header = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../include/dualctl.h"),
    )
    .unwrap();
    let start = header.find("typedef struct dualctl_config {").unwrap();
    let end = start + header[start..].find("} dualctl_config;").unwrap();
    let body = &header[start..end];
    let mut fields = 0;
    let mut comment = String::new();
    for line in body.lines().skip(1) {
        let t = line.trim();
        if t.starts_with("/**") || t.starts_with('*') {
            comment.push_str(t);
            comment.push(' ');
            continue;
        }
        let Some(decl) = t.strip_suffix(';') else {
            continue;
        };
        let name = decl
            .split_whitespace()
            .last()
            .unwrap()
            .split('[')
            .next()
            .unwrap();
        if name != "size" && name != "kind" {
            let key = comment
                .split('`')
                .nth(1)
                .unwrap_or_else(|| panic!("{name}: no key in its comment: {comment}"));
            assert!(
                dualctl_study::config::schema::find(key).is_some(),
                "{name}: `{key}` is no scenario key"
            );
            // `[controller]` and `[simulation]` keys by their own name,
            // others with their section (`robot_r` sets `robot.r`).
            let (section, last) = key.split_once('.').unwrap();
            let own = matches!(section, "controller" | "simulation");
            assert!(
                if own {
                    name == last
                } else {
                    name == key.replace('.', "_")
                },
                "{name} sets `{key}`"
            );
            for restated in ["default", " in [", " in (", "0 = "] {
                assert!(
                    !comment.contains(restated),
                    "{name}: the comment restates the key's {restated:?}: {comment}"
                );
            }
            fields += 1;
        }
        comment.clear();
    }
    assert!(fields >= 20, "{fields} fields");
}

/// The fields of `typedef struct NAME { ... } NAME;` in the header, each
/// with its doc comment.
fn struct_fields(header: &str, name: &str) -> Vec<(String, String)> {
    let start = header
        .find(&format!("typedef struct {name} {{"))
        .unwrap_or_else(|| panic!("no struct {name}"));
    let end = start + header[start..].find(&format!("}} {name};")).unwrap();
    let mut out = Vec::new();
    let mut comment = String::new();
    for line in header[start..end].lines().skip(1) {
        let t = line.trim();
        if t.starts_with("/**") || t.starts_with('*') {
            comment.push_str(t);
            comment.push(' ');
            continue;
        }
        let Some(decl) = t.strip_suffix(';') else {
            continue;
        };
        let field = decl
            .split_whitespace()
            .last()
            .unwrap()
            .trim_start_matches('*')
            .split('[')
            .next()
            .unwrap();
        out.push((field.to_string(), std::mem::take(&mut comment)));
    }
    out
}

/// The trajectory config struct is checked against the schema as the
/// controller's: each field but `size` and `waypoints_len` names, first in
/// its comment, the `[trajectory]` key it sets, that key exists, the field
/// is named as the key (but `figure_eight_size`, `trajectory.size`: `size`
/// is the struct's size), every key of the section has its field, and no
/// comment restates a default or range.
#[test]
fn the_c_trajectory_fields_are_the_trajectory_keys() {
    let header = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../include/dualctl.h"),
    )
    .unwrap();
    let mut keys = Vec::new();
    for (name, comment) in struct_fields(&header, "dualctl_trajectory_config") {
        if name == "size" || name == "waypoints_len" {
            continue;
        }
        let key = comment
            .split('`')
            .nth(1)
            .unwrap_or_else(|| panic!("{name}: no key in its comment: {comment}"));
        assert!(
            dualctl_study::config::schema::find(key).is_some(),
            "{name}: `{key}` is no scenario key"
        );
        let want = if name == "figure_eight_size" {
            "trajectory.size".to_string()
        } else {
            format!("trajectory.{name}")
        };
        assert_eq!(key, want, "{name} sets `{key}`");
        for restated in ["default", " in [", " in (", "0 = "] {
            assert!(
                !comment.contains(restated),
                "{name}: the comment restates the key's {restated:?}: {comment}"
            );
        }
        keys.push(key.to_string());
    }
    // Every key of the section has its field.
    let section: Vec<String> = toml::Value::try_from(dualctl_study::Scenario::default())
        .unwrap()
        .get("trajectory")
        .and_then(|t| t.as_table())
        .unwrap()
        .keys()
        .map(|k| format!("trajectory.{k}"))
        .collect();
    for k in &section {
        assert!(
            keys.contains(k),
            "`{k}` has no field in dualctl_trajectory_config"
        );
    }
    assert_eq!(keys.len(), section.len(), "{keys:?}");
}
