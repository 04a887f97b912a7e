//! `plunge sweep --slurm`: the sweep as two Slurm job arrays — bed preparation (one task per bed
//! seed) and impacts (one task per manifest line, after the beds) — written as ordinary sbatch
//! scripts, and submitted with `--submit`. Each task runs `plunge sweep --out OUT --task N` on the
//! shared folder, so a re-submitted array skips the runs already done.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context;
use plunge_format::output::PartialFile;

/// Options of the batch arrays (each with a default that suits one impact per task).
#[derive(clap::Args, Debug, Clone)]
pub struct SlurmArgs {
    /// Write Slurm sbatch scripts (OUT/slurm/) instead of running the sweep here.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: also submit them (impacts `--dependency=afterok` on the beds) and print the job ids.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: only the runs (and beds) not done yet, e.g. after failures (see --status).
    #[arg(long, requires = "slurm")]
    pub only_missing: bool,
    /// Slurm partition [default: the cluster's default partition].
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm account to charge [default: the user's default account].
    #[arg(long)]
    pub account: Option<String>,
    /// Wall-time limit of one task, in Slurm's format ([D-]HH:MM:SS).
    #[arg(long, default_value = "01:00:00")]
    pub time_limit: String,
    /// Memory of one task (MiB).
    #[arg(long, default_value_t = 2048)]
    pub mem_mib: u64,
    /// CPUs of one task.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: u32,
    /// An extra `#SBATCH` option for both arrays, e.g. `--sbatch-line=--qos=short` (repeatable).
    #[arg(long = "sbatch-line", value_name = "OPTION")]
    pub sbatch_lines: Vec<String>,
    /// The plunge executable the tasks run (must be visible from the compute nodes)
    /// [default: this executable].
    #[arg(long)]
    pub plunge_bin: Option<PathBuf>,
}

/// Slurm's `--array` list for task ids, with runs of consecutive ids as ranges ("0-3,7,9-10").
pub fn array_spec(tasks: &[usize]) -> String {
    let mut spec = String::new();
    let mut k = 0;
    while k < tasks.len() {
        let start = tasks[k];
        while k + 1 < tasks.len() && tasks[k + 1] == tasks[k] + 1 {
            k += 1;
        }
        if !spec.is_empty() {
            spec.push(',');
        }
        if tasks[k] == start {
            let _ = write!(spec, "{start}");
        } else {
            let _ = write!(spec, "{start}-{}", tasks[k]);
        }
        k += 1;
    }
    spec
}

/// Quotes a word for a POSIX shell.
fn shell_quote(word: &str) -> String {
    format!("'{}'", word.replace('\'', r"'\''"))
}

/// One array of the sweep, ready to be written as a script.
pub struct ArraySpec<'a> {
    /// Job name and script name (`plunge-<name>`, `<name>.sbatch`).
    pub name: &'a str,
    /// What the script is for (its header comment).
    pub purpose: &'a str,
    /// The array's task ids.
    pub tasks: &'a [usize],
    /// The `plunge sweep` flag that takes the task id (`--task` or `--bed-task`).
    pub task_flag: &'a str,
}

impl SlurmArgs {
    /// The sbatch script of one array: options as `#SBATCH` lines, then the task's command.
    fn script(&self, array: &ArraySpec, out: &Path, bed_cache: Option<&Path>, plunge: &Path) -> String {
        let logs = out.join("slurm").join("logs");
        let mut s = String::from("#!/bin/bash\n");
        let _ = writeln!(s, "# {} (written by `plunge sweep --slurm`; edit freely).", array.purpose);
        let _ = writeln!(s, "#SBATCH --job-name=plunge-{}", array.name);
        let _ = writeln!(s, "#SBATCH --array={}", array_spec(array.tasks));
        // Slurm expands %-patterns in the path: a literal % of the folder is written %%.
        let _ = writeln!(s, "#SBATCH --output={}/{}-%A_%a.log", logs.display().to_string().replace('%', "%%"), array.name);
        let _ = writeln!(s, "#SBATCH --time={}", self.time_limit);
        let _ = writeln!(s, "#SBATCH --mem={}M", self.mem_mib);
        let _ = writeln!(s, "#SBATCH --cpus-per-task={}", self.cpus_per_task);
        // SIGTERM to plunge (the batch shell, by `exec`) two minutes before the time limit: it
        // finishes the running impact's recording as interrupted, and a rerun or a requeue of the
        // task continues it from its last checkpoint (`plunge sweep` does).
        let _ = writeln!(s, "#SBATCH --signal=B:TERM@120");
        let _ = writeln!(s, "#SBATCH --requeue");
        if let Some(p) = &self.partition {
            let _ = writeln!(s, "#SBATCH --partition={p}");
        }
        if let Some(a) = &self.account {
            let _ = writeln!(s, "#SBATCH --account={a}");
        }
        for line in &self.sbatch_lines {
            let _ = writeln!(s, "#SBATCH {line}");
        }
        let cache = bed_cache.map_or_else(String::new, |dir| format!(" --bed-cache {}", shell_quote(&dir.display().to_string())));
        let _ = writeln!(
            s,
            "exec {} --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" sweep --out {}{cache} {} \"$SLURM_ARRAY_TASK_ID\"",
            shell_quote(&plunge.display().to_string()),
            shell_quote(&out.display().to_string()),
            array.task_flag
        );
        s
    }

    /// Writes the scripts of the non-empty arrays under OUT/slurm/ (their tasks using the bed
    /// cache `bed_cache`, if any) and prints how to submit them; with `--submit`, submits them
    /// (the impacts after the beds) and prints the job ids.
    pub fn write_and_submit(&self, out: &Path, bed_cache: Option<&Path>, beds: &[usize], runs: &[usize]) -> anyhow::Result<()> {
        let plunge = match &self.plunge_bin {
            Some(p) => p.clone(),
            None => std::env::current_exe().context("cannot find this executable (give --plunge-bin)")?,
        };
        let dir = out.join("slurm");
        std::fs::create_dir_all(dir.join("logs")).with_context(|| format!("cannot create {}", dir.display()))?;
        let arrays = [
            ArraySpec { name: "beds", purpose: "plunge sweep: bed preparation, one task per bed seed", tasks: beds, task_flag: "--bed-task" },
            ArraySpec { name: "impacts", purpose: "plunge sweep: impacts, one task per manifest line", tasks: runs, task_flag: "--task" },
        ];
        let mut scripts = Vec::new();
        for array in &arrays {
            let path = dir.join(format!("{}.sbatch", array.name));
            if array.tasks.is_empty() {
                // An older script of this array would run what is already done.
                if path.exists() {
                    std::fs::remove_file(&path).with_context(|| format!("cannot remove {}", path.display()))?;
                }
                continue;
            }
            PartialFile::write(&path, self.script(array, out, bed_cache, &plunge).as_bytes())?;
            plunge_format::stdoutln!("wrote {} ({} task{})", path.display(), array.tasks.len(), if array.tasks.len() == 1 { "" } else { "s" });
            scripts.push((array.name, path));
        }
        if scripts.is_empty() {
            plunge_format::stdoutln!("nothing to run: every run of the sweep is done");
            return Ok(());
        }
        if !self.submit {
            plunge_format::stdoutln!("submit with:");
            match scripts.as_slice() {
                [(_, beds), (_, impacts)] => plunge_format::stdoutln!(
                    "  sbatch --dependency=afterok:$(sbatch --parsable {}) {}",
                    beds.display(),
                    impacts.display()
                ),
                _ => scripts.iter().for_each(|(_, p)| plunge_format::stdoutln!("  sbatch {}", p.display())),
            }
            return Ok(());
        }
        let mut after: Option<String> = None;
        for (name, path) in &scripts {
            let mut cmd = Command::new("sbatch");
            cmd.arg("--parsable");
            if let Some(id) = &after {
                cmd.arg(format!("--dependency=afterok:{id}"));
            }
            let output = cmd.arg(path).output().context("cannot run sbatch (is Slurm's client on PATH?)")?;
            anyhow::ensure!(
                output.status.success(),
                "sbatch {} failed ({}): {}",
                path.display(),
                output.status,
                String::from_utf8_lossy(&output.stderr).trim()
            );
            // --parsable prints "jobid" or "jobid;cluster".
            let text = String::from_utf8_lossy(&output.stdout);
            let id = text.trim().split(';').next().unwrap_or_default().to_string();
            anyhow::ensure!(!id.is_empty(), "sbatch {} printed no job id", path.display());
            plunge_format::stdoutln!("submitted {name}: job {id}");
            after = Some(id);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::array_spec;

    #[test]
    fn array_spec_joins_consecutive_tasks_into_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[0, 2, 3, 4, 7, 9, 10]), "0,2-4,7,9-10");
        assert_eq!(array_spec(&[5]), "5");
        assert_eq!(array_spec(&[]), "");
    }
}
