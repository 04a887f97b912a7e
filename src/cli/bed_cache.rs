//! The bed cache (`--bed-cache DIR` of `plunge sweep` and `plunge accuracy`): settled beds kept
//! under the key of what their preparation computes from, so a sweep or study whose bed an
//! earlier one already prepared, with this very program, copies it instead of settling it again.
//!
//! A bed's key is the SHA-256 of the program's own bytes, the bed recording's options and the
//! bed's [`Preparation`] (starting discs, settling stepper, stop rule: everything the settling
//! run reads). Equal keys give the same bed bits (the simulator is deterministic); a scene key
//! that changes the bed changes the preparation, so it cannot be left out of the key by
//! mistake. Hashing the program makes a rebuild start afresh: conservative, never stale. A
//! cached file keeps the metadata of the command that prepared it (its scene, with that sweep's
//! first projectile and speed, which played no part in the bed).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::Context;
use plunge::bed::settle::Preparation;
use plunge::record::metadata::{file_sha256, sha256_hex};
use plunge::record::read::read_bed;
use plunge::record::RecorderOptions;
use plunge::scene::Scene;
use plunge_format::output::PartialFile;

use super::prepare::prepare_and_write;
use super::record_args::RecordArgs;

/// A folder of beds named by their keys (`bed-<key>.mcap`).
#[derive(Debug)]
pub struct BedCache {
    dir: PathBuf,
    /// SHA-256 of this program's executable.
    program_sha256: String,
    /// One lock per key being prepared here, so that the workers of one sweep wanting the same
    /// bed (combinations of `[vary]` with one preparation) settle it once and copy it.
    preparing: Mutex<HashMap<String, Arc<Mutex<()>>>>,
}

impl BedCache {
    /// The cache in `dir` (created if missing), for beds prepared by this program.
    pub fn open(dir: &Path) -> anyhow::Result<BedCache> {
        std::fs::create_dir_all(dir).with_context(|| format!("--bed-cache: cannot create {}", dir.display()))?;
        let dir = dir.canonicalize().with_context(|| format!("--bed-cache: cannot resolve {}", dir.display()))?;
        let program = std::env::current_exe().context("--bed-cache: cannot find this executable")?;
        let program_sha256 = file_sha256(&program).with_context(|| format!("--bed-cache: cannot read {}", program.display()))?;
        Ok(BedCache { dir, program_sha256, preparing: Mutex::default() })
    }

    /// The cache's folder (absolute).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The key of `scene`'s bed recorded with `options`.
    pub fn key(&self, scene: &Scene, options: &RecorderOptions) -> anyhow::Result<String> {
        let preparation = Preparation::of(scene)?;
        // Debug prints every f64 in its shortest exact form, so equal text is equal bits; its
        // layout can change only with the program, whose digest comes first.
        let text = format!("plunge bed cache 1\n{}\n{options:?}\n{preparation:?}", self.program_sha256);
        Ok(sha256_hex(text.as_bytes()))
    }

    /// Where the bed of `key` is kept.
    pub fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("bed-{key}.mcap"))
    }

    /// Copies the cached bed of `key` to `destination`; `Ok(false)` when there is none, or only
    /// a damaged one (named in a warning; preparing the bed again replaces it).
    pub fn fetch(&self, key: &str, destination: &Path) -> anyhow::Result<bool> {
        let cached = self.path(key);
        if !cached.exists() {
            return Ok(false);
        }
        if let Err(e) = read_bed(&cached) {
            plunge_format::stderrln!("warning: bed cache: {e}; preparing the bed again");
            return Ok(false);
        }
        let bytes = std::fs::read(&cached).with_context(|| format!("bed cache: cannot read {}", cached.display()))?;
        PartialFile::write(destination, &bytes).with_context(|| format!("cannot write {}", destination.display()))?;
        Ok(true)
    }

    /// Keeps a copy of the bed just prepared at `source` under `key`. A cache that cannot be
    /// written costs the next sweep a preparation, not this one its bed: a warning.
    pub fn keep(&self, key: &str, source: &Path) {
        let cached = self.path(key);
        if let Err(e) = std::fs::read(source).and_then(|bytes| PartialFile::write(&cached, &bytes)) {
            plunge_format::stderrln!("warning: bed cache: cannot keep {} as {}: {e}", source.display(), cached.display());
        }
    }
}

/// Prepares `scene`'s bed into `path` as `plunge prepare` records it, or copies it from `cache`
/// when the cache has it (and keeps it there once prepared).
pub fn prepare_bed(scene: &Scene, path: &Path, cache: Option<&BedCache>) -> anyhow::Result<()> {
    let record = RecordArgs::default();
    let Some(cache) = cache else {
        prepare_and_write(scene, path, &record, false)?;
        return Ok(());
    };
    let key = cache.key(scene, &record.options(RecorderOptions::prepare())?)?;
    let lock = Arc::clone(cache.preparing.lock().unwrap_or_else(|e| e.into_inner()).entry(key.clone()).or_default());
    let _preparing = lock.lock().unwrap_or_else(|e| e.into_inner());
    if !cache.fetch(&key, path)? {
        prepare_and_write(scene, path, &record, false)?;
        cache.keep(&key, path);
    }
    Ok(())
}
