//! Output files that appear whole or not at all, and never replace one of their inputs.
//!
//! A [`PartialFile`] is written under a temporary name in its destination's folder
//! (`NAME.<pid>-<k>.partial`) and renamed onto the destination once complete. So two writers
//! of one path never interleave (each file is whole; the last one renamed wins), a reader never
//! finds half a file under the final name, and a killed writer leaves its `.partial` file,
//! which `plunge-slice --recover` can still read.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Temporary files made by this process so far (makes each name unique between threads).
static MADE: AtomicU64 = AtomicU64::new(0);

/// Suffix of the temporary name of a file being written.
pub const PARTIAL_SUFFIX: &str = ".partial";

/// A destination path and the temporary path its content is written to first.
#[derive(Debug)]
pub struct PartialFile {
    partial: PathBuf,
    destination: PathBuf,
    /// Whether [`commit`](Self::commit) renames the file onto its destination.
    publish: bool,
}

impl PartialFile {
    /// A new temporary name beside `destination` (nothing is created yet): unique in this
    /// process by its counter, and between processes (on other nodes of a shared folder too)
    /// by the process id and a random number.
    pub fn new(destination: &Path) -> Self {
        let k = MADE.fetch_add(1, Ordering::Relaxed);
        // RandomState is seeded from the operating system's randomness.
        let salt = std::hash::BuildHasher::hash_one(&std::collections::hash_map::RandomState::new(), k) as u32;
        let mut name = destination.file_name().unwrap_or_default().to_os_string();
        name.push(format!(".{}-{k}-{salt:08x}{PARTIAL_SUFFIX}", std::process::id()));
        Self { partial: destination.with_file_name(name), destination: destination.to_path_buf(), publish: true }
    }

    /// Creates the temporary file, refusing one that exists (another writer's) and a
    /// destination that [`check_destination`](Self::check_destination) refuses.
    pub fn create(&self) -> std::io::Result<std::fs::File> {
        Self::check_destination(&self.destination)?;
        std::fs::OpenOptions::new().write(true).create_new(true).open(&self.partial)
    }

    /// Refuses a destination that exists and is not a regular file (a folder, a device node
    /// such as `/dev/null`, a named pipe, a socket): the rename would replace it by a regular
    /// file. Such sinks are not written (write to a regular file and copy it there). Commands
    /// call this before their work, so that a wrong `-o` costs nothing; [`create`](Self::create)
    /// calls it again.
    pub fn check_destination(destination: &Path) -> std::io::Result<()> {
        match std::fs::metadata(destination) {
            Ok(m) if !m.is_file() => {
                let kind = if m.is_dir() { "a folder" } else { "not a regular file (a device, pipe or socket)" };
                Err(std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    format!("output {} exists and is {kind}: refusing to replace it (name a regular file)", destination.display()),
                ))
            }
            Ok(_) => Ok(()),
            Err(_) => match destination.parent().filter(|d| !d.as_os_str().is_empty()) {
                Some(folder) if !folder.is_dir() => Err(std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!("cannot write {}: the folder {} does not exist", destination.display(), folder.display()),
                )),
                _ => Ok(()),
            },
        }
    }

    /// Keeps the file under its temporary name at [`commit`](Self::commit).
    pub fn unpublish(&mut self) {
        self.publish = false;
    }

    /// Where the content is written until [`commit`](Self::commit).
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// Where the content goes when complete.
    pub fn destination(&self) -> &Path {
        &self.destination
    }

    /// Flushes the complete temporary file to disk and renames it onto the destination
    /// (atomic on one filesystem), unless [`unpublish`](Self::unpublish)ed.
    pub fn commit(self) -> std::io::Result<()> {
        if !self.publish {
            return Ok(());
        }
        std::fs::File::open(&self.partial)
            .and_then(|f| f.sync_all())
            .map_err(|e| std::io::Error::new(e.kind(), format!("cannot flush {}: {e}", self.partial.display())))?;
        std::fs::rename(&self.partial, &self.destination).map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("cannot rename {} to {}: {e}", self.partial.display(), self.destination.display()),
            )
        })
    }

    /// Writes `bytes` to `destination` through a temporary file.
    pub fn write(destination: &Path, bytes: &[u8]) -> std::io::Result<()> {
        let file = Self::new(destination);
        file.create()
            .and_then(|mut f| std::io::Write::write_all(&mut f, bytes))
            .map_err(|e| std::io::Error::new(e.kind(), format!("cannot write {}: {e}", file.partial().display())))?;
        file.commit()
    }

    /// Removes the temporary files of earlier writers of `destination` (killed, or stopped by
    /// a full disk) that nobody has written to since `since`, once `destination` is whole: a
    /// rerun that succeeded supersedes them. A writer still at work touches its file, so it is
    /// left alone. Returns what was removed.
    pub fn remove_stale_leftovers(destination: &Path, since: std::time::SystemTime) -> Vec<PathBuf> {
        Self::leftovers(destination)
            .into_iter()
            .filter(|p| std::fs::metadata(p).and_then(|m| m.modified()).is_ok_and(|t| t < since))
            .filter(|p| std::fs::remove_file(p).is_ok())
            .collect()
    }

    /// The temporary files of writers of `destination` that exist now (unfinished: still being
    /// written, or left by a killed writer).
    pub fn leftovers(destination: &Path) -> Vec<PathBuf> {
        let Some(name) = destination.file_name().and_then(|n| n.to_str()) else { return Vec::new() };
        let dir = match destination.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
        let prefix = format!("{name}.");
        let mut found: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(PARTIAL_SUFFIX))
            })
            .collect();
        found.sort();
        found
    }
}

/// An output that would overwrite one of the command's inputs.
#[derive(Debug, thiserror::Error)]
#[error("output {output} is the same file as the {role} {input}: refusing to overwrite it (choose another output)")]
pub struct SameFile {
    /// The output as given.
    pub output: String,
    /// What the input is (e.g. "bed").
    pub role: &'static str,
    /// The input as given.
    pub input: String,
}

/// Refuses an `output` that is the file `input` (same file by identity: through `..`, links
/// or another spelling). An output that does not exist yet cannot be an input.
pub fn refuse_same_file(input: &Path, role: &'static str, output: &Path) -> Result<(), SameFile> {
    if same_file::is_same_file(input, output).unwrap_or(false) {
        return Err(SameFile { output: output.display().to_string(), role, input: input.display().to_string() });
    }
    Ok(())
}
