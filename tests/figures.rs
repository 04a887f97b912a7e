//! Every figure shipped under docs/ is listed in docs/figures.md with the command that makes it,
//! and every figure listed there exists.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn docs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs")
}

/// Image files under `dir`, as paths relative to docs/.
fn images(dir: &Path, out: &mut BTreeSet<String>) {
    for entry in std::fs::read_dir(dir).expect("docs folder") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            images(&path, out);
        } else if path.extension().is_some_and(|e| e == "png" || e == "svg") {
            out.insert(path.strip_prefix(docs()).expect("under docs").display().to_string());
        }
    }
}

/// The figures the manifest's rows name in their first column (each in backticks).
fn listed(manifest: &str) -> BTreeSet<String> {
    manifest
        .lines()
        .filter(|l| l.starts_with("| `"))
        .flat_map(|row| row.split('|').nth(1).unwrap_or_default().split('`').skip(1).step_by(2).map(str::to_string).collect::<Vec<_>>())
        .collect()
}

#[test]
fn every_shipped_figure_has_its_command() {
    let manifest = std::fs::read_to_string(docs().join("figures.md")).expect("docs/figures.md");
    let mut shipped = BTreeSet::new();
    images(&docs(), &mut shipped);
    let listed = listed(&manifest);
    let unlisted: Vec<&String> = shipped.difference(&listed).collect();
    assert!(unlisted.is_empty(), "figures under docs/ without a row in docs/figures.md: {unlisted:?}");
    let missing: Vec<&String> = listed.difference(&shipped).collect();
    assert!(missing.is_empty(), "docs/figures.md lists figures that do not exist: {missing:?}");
}
