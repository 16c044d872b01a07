//! The Slurm job-array script of a sharded sweep. mountsweep plans and shards; Slurm schedules.
//!
//! The script submits a job array of N tasks, task K running `mountsweep run SWEEP --shard K/N`,
//! then a merge job that waits for the whole array (`afterok`) and writes the sweep's table.

use std::fmt::Write as _;
use std::path::Path;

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

/// Quotes a word for bash.
fn q(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-=:,%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The submission script: run it with `bash` where `sbatch` is. `exe` is the mountsweep binary,
/// `workdir` the folder results paths are relative to, `shards` the tasks to submit.
pub fn script(
    sweep: &Path,
    name: &str,
    exe: &Path,
    workdir: &Path,
    shards: &[u64],
    o: &SlurmOptions,
) -> String {
    let n = o.shards;
    let exe = q(&exe.display().to_string());
    let sweep = q(&sweep.display().to_string());
    let mut directives = vec![
        format!("--job-name={}", q(&format!("ms-{name}"))),
        format!("--array={}", array_spec(shards, n, o.throttle)),
        format!("--cpus-per-task={}", o.cpus_per_task),
        format!("--output=results/{name}.shards/slurm-%A_%a.log"),
        "--requeue".to_string(),
    ];
    for (flag, v) in [
        ("time", &o.time),
        ("partition", &o.partition),
        ("mem", &o.mem),
        ("account", &o.account),
    ] {
        if let Some(v) = v {
            directives.push(format!("--{flag}={}", q(v)));
        }
    }
    let mut s = String::new();
    let _ = writeln!(s, "#!/usr/bin/env bash");
    let _ = writeln!(
        s,
        "# mountsweep {}: sweep {name} as a Slurm job array of {n} shards and a merge job.",
        crate::VERSION
    );
    let _ = writeln!(s, "# Submit with: bash THIS_FILE   (where sbatch is)");
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "cd {}", q(&workdir.display().to_string()));
    let _ = writeln!(s, "mkdir -p results/{name}.shards");
    let _ = writeln!(s, "array=$(sbatch --parsable <<'MOUNTSWEEP_ARRAY'");
    let _ = writeln!(s, "#!/usr/bin/env bash");
    for d in &directives {
        let _ = writeln!(s, "#SBATCH {d}");
    }
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(
        s,
        "exec {exe} run {sweep} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\""
    );
    let _ = writeln!(s, "MOUNTSWEEP_ARRAY");
    let _ = writeln!(s, ")");
    let _ = writeln!(s, "array=${{array%%;*}}");
    let _ = writeln!(
        s,
        "merge=$(sbatch --parsable --dependency=afterok:\"$array\" <<'MOUNTSWEEP_MERGE'"
    );
    let _ = writeln!(s, "#!/usr/bin/env bash");
    let _ = writeln!(s, "#SBATCH --job-name={}", q(&format!("ms-{name}-merge")));
    let _ = writeln!(s, "#SBATCH --cpus-per-task=1");
    let _ = writeln!(
        s,
        "#SBATCH --output=results/{name}.shards/slurm-merge-%j.log"
    );
    for (flag, v) in [("partition", &o.partition), ("account", &o.account)] {
        if let Some(v) = v {
            let _ = writeln!(s, "#SBATCH --{flag}={}", q(v));
        }
    }
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(
        s,
        "exec {exe} merge results/{name}.shards --out results/{name}.parquet"
    );
    let _ = writeln!(s, "MOUNTSWEEP_MERGE");
    let _ = writeln!(s, ")");
    let _ = writeln!(
        s,
        "echo \"submitted array $array and merge ${{merge%%;*}}\""
    );
    s
}
