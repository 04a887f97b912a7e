//! Helpers shared by the integration tests that drive the `plunge` command line.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A scratch folder, removed when the test passes and kept (and named) when it fails.
pub struct TempDir(PathBuf);

impl TempDir {
    /// A fresh folder `plunge-test-<pid>-<name>` in the system's temporary folder.
    pub fn new(name: &str) -> Self {
        let path = std::env::temp_dir().join(format!("plunge-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Self(path)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// A path inside the folder.
    pub fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// Writes `text` into the folder's file `name`; returns its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let path = self.join(name);
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} for inspection", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// The `plunge` binary, run in `dir` with no stdin.
pub fn plunge_cmd(dir: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_plunge"));
    cmd.current_dir(dir).stdin(Stdio::null());
    cmd
}

/// A command's status and outputs, for failure messages.
pub fn describe(what: &str, out: &Output) -> String {
    format!(
        "{what}: {}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Runs a command; panics only if it cannot start.
pub fn output(what: &str, cmd: &mut Command) -> Output {
    cmd.output().unwrap_or_else(|e| panic!("{what}: cannot start plunge: {e}"))
}

/// Runs a CLI command that must succeed; returns its output.
pub fn run_ok(what: &str, cmd: &mut Command) -> Output {
    let out = output(what, cmd);
    assert!(out.status.success(), "{}", describe(what, &out));
    out
}

/// The checkpoint step a `plunge resume` said it resumed from ("resuming from step N …").
pub fn resumed_from_step(out: &Output) -> u64 {
    String::from_utf8_lossy(&out.stderr)
        .split("resuming from step ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{}", describe("resume", out)))
}

/// The small scene fixture (60 discs).
pub fn small_scene_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/small.toml")
}

/// `plunge prepare` of the small scene into `dir/bed.mcap`; that path.
pub fn prepare_small_bed(dir: &TempDir) -> PathBuf {
    let bed = dir.join("bed.mcap");
    run_ok("prepare", plunge_cmd(dir.path()).arg("prepare").arg("--scene").arg(small_scene_path()).arg("-o").arg(&bed));
    bed
}

/// The small scene's TOML with `edit` applied (tables are created as needed).
pub fn scene_toml(edit: impl FnOnce(&mut toml::Table)) -> String {
    let path = small_scene_path();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut table: toml::Table = text.parse().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    edit(&mut table);
    toml::to_string(&table).expect("a TOML table serialises")
}

/// The table at dotted `path` (`"contact.bed_bed"`), created as needed.
pub fn section<'a>(t: &'a mut toml::Table, path: &str) -> &'a mut toml::Table {
    path.split('.').fold(t, |t, name| {
        t.entry(name.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap_or_else(|| panic!("[{name}] is not a table"))
    })
}

/// Sets `table.key = value` (the table at a dotted path, created as needed).
pub fn set(t: &mut toml::Table, table: &str, key: &str, value: impl Into<toml::Value>) {
    section(t, table).insert(key.to_string(), value.into());
}

/// Every pair of indices i < j below n, i first.
pub fn index_pairs(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).flat_map(move |i| (i + 1..n).map(move |j| (i, j)))
}

/// Messages per topic of a finished recording, from its summary's statistics.
pub fn topic_counts(path: &Path) -> std::collections::BTreeMap<String, u64> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let summary = mcap::Summary::read(&bytes).expect("summary").expect("a summary");
    let stats = summary.stats.expect("statistics");
    summary.channels.values().map(|c| (c.topic.clone(), stats.channel_message_counts.get(&c.id).copied().unwrap_or(0))).collect()
}
