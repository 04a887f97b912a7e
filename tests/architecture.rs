//! The dependency rules of DESIGN.md §3, checked on the sources: physics imports nothing of
//! scenes, recordings, MCAP or FlatBuffers; the recorder knows no contact law; the tools and
//! schemas crates never depend on the simulator.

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

fn dependencies(manifest: &str) -> Vec<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(manifest);
    let text = std::fs::read_to_string(path).expect("manifest");
    let value: toml::Value = toml::from_str(&text).expect("manifest TOML");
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

#[test]
fn tools_and_schemas_never_depend_on_the_simulator() {
    let tools = dependencies("tools/Cargo.toml");
    assert!(tools.contains(&"plunge-schemas".to_string()), "tools should read recordings through plunge-schemas");
    assert!(!tools.contains(&"plunge".to_string()), "plunge-tools depends on the simulator: {tools:?}");
    let schemas = dependencies("schemas/Cargo.toml");
    assert!(!schemas.iter().any(|d| d == "plunge" || d == "plunge-tools"), "plunge-schemas depends on {schemas:?}");
    for (path, text) in sources("tools/src") {
        // `plunge_schemas::plunge::…` is the schemas' namespace; a bare `plunge::` path
        // would be the simulator crate.
        for pattern in ["use plunge::", " plunge::", "(plunge::", "<plunge::", "&plunge::"] {
            assert!(!text.contains(pattern), "{path} uses the simulator crate ({pattern:?})");
        }
    }
}
