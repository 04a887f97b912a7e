//! The dependency rules of DESIGN.md §3, checked on the sources: physics imports nothing of
//! scenes, recordings, MCAP or FlatBuffers; the recorder knows no contact law; the layers are
//! schemas → format → {simulator library, tools} → the `plunge` program: the simulator library
//! and the tools both read and write recordings through `plunge-format`, neither depends on
//! the other, and only the program (src/main.rs, src/cli) uses both.

use std::path::Path;

fn sources(dir: &str) -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("source folder") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push((path.display().to_string(), std::fs::read_to_string(&path).expect("source")));
            }
        }
    }
    assert!(!out.is_empty(), "no sources under {dir}");
    out
}

/// A manifest (`Cargo.toml` under the repository), parsed.
fn manifest(path: &str) -> toml::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    toml::from_str(&std::fs::read_to_string(path).expect("manifest")).expect("manifest TOML")
}

fn dependencies(manifest_path: &str) -> Vec<String> {
    let value = manifest(manifest_path);
    ["dependencies", "dev-dependencies", "build-dependencies"]
        .iter()
        .filter_map(|section| value.get(section).and_then(|d| d.as_table()))
        .flat_map(|t| t.keys().cloned())
        .collect()
}

#[test]
fn physics_knows_nothing_of_scenes_recordings_or_file_formats() {
    for (path, text) in sources("src/physics") {
        for banned in ["mcap", "flatbuffers", "plunge_schemas", "plunge_tools", "crate::record", "crate::scene", "crate::run", "crate::bed"] {
            assert!(!text.contains(banned), "{path} mentions {banned}");
        }
    }
}

#[test]
fn the_recorder_knows_no_contact_law() {
    for (path, text) in sources("src/record") {
        for banned in ["ContactLaw", "PairLaws", "physics::law", "normal_stiffness", "friction_coefficient"] {
            assert!(!text.contains(banned), "{path} mentions {banned}");
        }
    }
}

/// A bare `plunge::` path is the simulator crate (`plunge_schemas::plunge::…` is the schemas'
/// namespace).
const SIMULATOR_PATHS: [&str; 5] = ["use plunge::", " plunge::", "(plunge::", "<plunge::", "&plunge::"];

#[test]
fn tools_schemas_and_format_never_depend_on_the_simulator() {
    let tools = dependencies("tools/Cargo.toml");
    assert!(tools.contains(&"plunge-format".to_string()), "tools should read recordings through plunge-format");
    assert!(!tools.contains(&"plunge".to_string()), "plunge-tools depends on the simulator: {tools:?}");
    let schemas = dependencies("schemas/Cargo.toml");
    assert!(!schemas.iter().any(|d| d.starts_with("plunge")), "plunge-schemas depends on {schemas:?}");
    let format = dependencies("format/Cargo.toml");
    assert!(!format.iter().any(|d| d == "plunge" || d == "plunge-tools"), "plunge-format depends on {format:?}");
    for dir in ["tools/src", "format/src"] {
        for (path, text) in sources(dir) {
            for pattern in SIMULATOR_PATHS {
                assert!(!text.contains(pattern), "{path} uses the simulator crate ({pattern:?})");
            }
        }
    }
    for (path, text) in sources("format/src") {
        assert!(!text.contains("plunge_tools"), "{path} uses the tools");
    }
}

/// The simulator library reads and writes recordings through plunge-format only; the tools are
/// an optional dependency that only the `cli` feature (the `plunge` program) turns on.
#[test]
fn the_simulator_library_never_depends_on_the_tools() {
    let manifest = manifest("Cargo.toml");
    let table = manifest["dependencies"].as_table().expect("[dependencies]");
    assert!(table.contains_key("plunge-format"), "the simulator should read recordings through plunge-format");
    let tools = table.get("plunge-tools").and_then(|t| t.as_table()).expect("plunge-tools, for the program");
    assert_eq!(tools.get("optional").and_then(|o| o.as_bool()), Some(true), "plunge-tools must be optional: only the program uses it");
    let cli: Vec<&str> = manifest["features"]["cli"].as_array().expect("feature cli").iter().filter_map(|v| v.as_str()).collect();
    assert_eq!(cli, ["dep:plunge-tools"]);
    let bins = manifest["bin"].as_array().expect("[[bin]]");
    assert!(bins.iter().all(|b| b["required-features"].as_array().is_some_and(|f| f.iter().any(|f| f.as_str() == Some("cli")))), "the program needs cli");
    for (path, text) in sources("src") {
        if path.contains("/src/cli/") || path.ends_with("/src/main.rs") {
            continue;
        }
        assert!(!text.contains("plunge_tools"), "{path} (the simulator library) uses the tools");
    }
}
