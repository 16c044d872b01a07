//! The Slurm job-array script of a sharded sweep. mountsweep plans and shards; Slurm schedules.
//!
//! The script submits a job array of N tasks, task K running `mountsweep run SWEEP --shard K/N`,
//! then a merge job that waits for the whole array (`afterok`) and writes the sweep's table.
//! Each job's script reaches sbatch as one single-quoted word, never a here-document: paths
//! and options are quoted for the shell and for sbatch's `#SBATCH` reader, and a value no
//! quoting makes safe (a control character, a path not in UTF-8) is refused.

use std::fmt::Write as _;
use std::path::Path;

use super::plan::Plan;
use super::store::{self, StoreError};

/// sbatch options of the array tasks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    pub shards: u64,
    pub cpus_per_task: u32,
    /// `--time`, e.g. `02:00:00`.
    pub time: Option<String>,
    pub partition: Option<String>,
    /// `--mem`, e.g. `4G`.
    pub mem: Option<String>,
    /// At most this many tasks at once (`%M`).
    pub throttle: Option<u32>,
    pub account: Option<String>,
}

/// `0-3` for all shards, or `1,3` for some, with `%M` when throttled.
pub fn array_spec(shards: &[u64], all: u64, throttle: Option<u32>) -> String {
    let mut spec = if shards.len() as u64 == all {
        format!("0-{}", all - 1)
    } else {
        shards
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(",")
    };
    if let Some(m) = throttle {
        let _ = write!(spec, "%{m}");
    }
    spec
}

/// A value the script would carry that no quoting makes safe (bad input): a control
/// character (a line break would end the line it stands on, and what follows would be read as
/// the next line), or a path that is not UTF-8 (it would be written changed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what} {shown} {why}; the Slurm script writes it into shell and #SBATCH lines, which \
     cannot carry it safely: {fix}"
)]
pub struct UnsafeValue {
    /// What the value is: `--partition`, `the sweep file`, …
    pub what: String,
    /// The value as Rust's debug form writes it, control characters escaped.
    pub shown: String,
    why: String,
    fix: &'static str,
}

/// `value`, or why the script cannot carry it.
fn carried<'a>(
    what: &str,
    value: Option<&'a str>,
    lossy: &str,
    fix: &'static str,
) -> Result<&'a str, UnsafeValue> {
    let refuse = |why: String| UnsafeValue {
        what: what.to_string(),
        shown: format!("{lossy:?}"),
        why,
        fix,
    };
    let Some(value) = value else {
        return Err(refuse("is not valid UTF-8".into()));
    };
    match value.chars().find(|c| c.is_control()) {
        Some(c) => Err(refuse(format!(
            "holds a control character (U+{:04X})",
            u32::from(c)
        ))),
        None => Ok(value),
    }
}

/// `path` as text, or why the script cannot carry it.
fn carried_path<'a>(what: &str, path: &'a Path, fix: &'static str) -> Result<&'a str, UnsafeValue> {
    carried(what, path.to_str(), &path.to_string_lossy(), fix)
}

/// Quotes a word for bash: single quotes, each `'` written `'\''`, so nothing in it is
/// expanded and nothing ends the quoting early.
fn q(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-=:,%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Quotes a value for an `#SBATCH` line as sbatch reads one: in double quotes, `\` and `"`
/// escaped with a backslash (sbatch's reader takes a backslash as an escape inside quotes
/// too, and older ones know no single quotes). Bash sees the line as a comment.
fn directive(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-=:,%".contains(c))
    {
        s.to_string()
    } else {
        format!("\"{}\"", s.replace('\\', r"\\").replace('"', "\\\""))
    }
}

/// `text` as one single-quoted bash word, lines and all: its `'` written `'\''`, so that no
/// line of it can end the word, whatever the line holds (no here-document, whose fixed
/// delimiter a line of the text could equal).
fn word(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// The submission script: run it with `bash` where `sbatch` is. `exe` is the mountsweep binary,
/// `workdir` the folder results paths are relative to, `shards` the tasks to submit. Each job's
/// script goes to sbatch on its standard input as one single-quoted word; a value with a
/// control character, or a path that is not UTF-8, is refused ([`UnsafeValue`]).
pub fn script(
    sweep: &Path,
    name: &str,
    exe: &Path,
    workdir: &Path,
    shards: &[u64],
    o: &SlurmOptions,
) -> Result<String, UnsafeValue> {
    let n = o.shards;
    let exe = q(carried_path(
        "the mountsweep binary",
        exe,
        "run a mountsweep installed under a path without them",
    )?);
    // The folder before the sweep file, whose absolute path holds the folder's.
    let workdir = q(carried_path(
        "the working folder",
        workdir,
        "run mountsweep slurm from a folder whose path has none",
    )?);
    let sweep = q(carried_path("the sweep file", sweep, "rename the file")?);
    let name = carried(
        "the sweep's name",
        Some(name),
        name,
        "set `name` in the sweep file",
    )?;
    let mut options = Vec::new();
    for (flag, v) in [
        ("time", &o.time),
        ("partition", &o.partition),
        ("mem", &o.mem),
        ("account", &o.account),
    ] {
        if let Some(v) = v {
            let what = format!("--{flag}");
            let fix = "give the option without control characters";
            options.push((flag, directive(carried(&what, Some(v), v, fix)?)));
        }
    }
    let array = array_job(&exe, &sweep, name, shards, o, &options);
    let merge = merge_job(&exe, name, &options);
    let mut s = String::new();
    let _ = writeln!(s, "#!/usr/bin/env bash");
    let _ = writeln!(
        s,
        "# mountsweep {}: sweep {name} as a Slurm job array of {n} shards and a merge job.",
        crate::VERSION
    );
    let _ = writeln!(s, "# Submit with: bash THIS_FILE   (where sbatch is)");
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "cd {workdir}");
    let _ = writeln!(s, "mkdir -p {}", q(&format!("results/{name}.shards")));
    let _ = writeln!(s, "array=$(sbatch --parsable <<< {})", word(&array));
    let _ = writeln!(s, "array=${{array%%;*}}");
    let _ = writeln!(
        s,
        "merge=$(sbatch --parsable --dependency=afterok:\"$array\" <<< {})",
        word(&merge)
    );
    let _ = writeln!(
        s,
        "echo \"submitted array $array and merge ${{merge%%;*}}\""
    );
    Ok(s)
}

/// Where the jobs' logs go, for sbatch's `--output`: sbatch expands `%` in a log's name (`%A`,
/// `%j`), so a `%` of the sweep's name is written `%%`.
fn logs(name: &str) -> String {
    format!("results/{}.shards", name.replace('%', "%%"))
}

/// The array's job script: task K runs shard K. `exe` and `sweep` are quoted for bash,
/// `options` (flag, value) for sbatch.
fn array_job(
    exe: &str,
    sweep: &str,
    name: &str,
    shards: &[u64],
    o: &SlurmOptions,
    options: &[(&str, String)],
) -> String {
    let n = o.shards;
    let mut job = String::new();
    let _ = writeln!(job, "#!/usr/bin/env bash");
    let _ = writeln!(
        job,
        "#SBATCH --job-name={}",
        directive(&format!("ms-{name}"))
    );
    let _ = writeln!(job, "#SBATCH --array={}", array_spec(shards, n, o.throttle));
    let _ = writeln!(job, "#SBATCH --cpus-per-task={}", o.cpus_per_task);
    let _ = writeln!(
        job,
        "#SBATCH --output={}",
        directive(&format!("{}/slurm-%A_%a.log", logs(name)))
    );
    let _ = writeln!(job, "#SBATCH --requeue");
    for (flag, v) in options {
        let _ = writeln!(job, "#SBATCH --{flag}={v}");
    }
    let _ = writeln!(job, "set -euo pipefail");
    let _ = write!(
        job,
        "exec {exe} run {sweep} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\""
    );
    job
}

/// The merge's job script, on the array's partition and account.
fn merge_job(exe: &str, name: &str, options: &[(&str, String)]) -> String {
    let mut job = String::new();
    let _ = writeln!(job, "#!/usr/bin/env bash");
    let _ = writeln!(
        job,
        "#SBATCH --job-name={}",
        directive(&format!("ms-{name}-merge"))
    );
    let _ = writeln!(job, "#SBATCH --cpus-per-task=1");
    let _ = writeln!(
        job,
        "#SBATCH --output={}",
        directive(&format!("{}/slurm-merge-%j.log", logs(name)))
    );
    for (flag, v) in options
        .iter()
        .filter(|(f, _)| ["partition", "account"].contains(f))
    {
        let _ = writeln!(job, "#SBATCH --{flag}={v}");
    }
    let _ = writeln!(job, "set -euo pipefail");
    let _ = write!(
        job,
        "exec {exe} merge {} --out {}",
        q(&format!("results/{name}.shards")),
        q(&format!("results/{name}.parquet"))
    );
    job
}

/// Whether the table at `path` is shard `k` of `n` of `plan` whole: it passes the checks every
/// reader makes (a damaged or conflicting table is the error, its jobs could not be run onto
/// it), is of this plan, and holds a result for each of the shard's jobs. No file is not
/// complete.
pub fn shard_complete(plan: &Plan, k: u64, n: u64, path: &Path) -> Result<bool, StoreError> {
    let share = plan.jobs().saturating_sub(k).div_ceil(n);
    match store::read_table(path, &plan.param_keys()) {
        Ok(table) => {
            Ok(table.meta.plan_hash == plan.plan_hash() && table.rows.len() as u64 == share)
        }
        Err(StoreError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
            Ok(false)
        }
        Err(e) => Err(e),
    }
}
