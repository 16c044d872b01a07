//! `mountsweep merge` and `mountsweep slurm`: sweeps larger than one machine.

use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::sweep::merge::{self, MergeError};
use mountsweep::sweep::slurm::{self, SlurmOptions};
use mountsweep::sweep::{Plan, SweepFile};

use super::Failure;
use super::sweep::{shard_path, shards_dir};

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard tables, parts, or folders of them (a folder's *.parts/ subfolders too).
    #[arg(required = true, value_name = "PART")]
    parts: Vec<PathBuf>,
    /// The merged table.
    #[arg(long, value_name = "FILE.parquet")]
    out: PathBuf,
}

#[derive(Debug, clap::Args)]
pub struct SlurmArgs {
    /// Sweep file (TOML).
    sweep: PathBuf,
    /// Number of array tasks; task K runs `--shard K/N`.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    shards: u64,
    /// CPUs per task, and so threads per shard.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    cpus_per_task: u32,
    /// Time limit per task (sbatch --time), e.g. 02:00:00.
    #[arg(long)]
    time: Option<String>,
    /// Partition (sbatch --partition).
    #[arg(long)]
    partition: Option<String>,
    /// Memory per task (sbatch --mem), e.g. 4G.
    #[arg(long)]
    mem: Option<String>,
    /// At most M tasks at once (%M in the array).
    #[arg(long, value_name = "M", value_parser = clap::value_parser!(u32).range(1..))]
    throttle: Option<u32>,
    /// Account to charge (sbatch --account).
    #[arg(long)]
    account: Option<String>,
    /// Only the shards whose table is not complete yet.
    #[arg(long)]
    missing: bool,
}

pub fn merge(args: MergeArgs) -> Result<(), Failure> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("parquet") {
        return Err(Failure::BadInput(anyhow!(
            "--out {}: expected a file name ending in .parquet",
            args.out.display()
        )));
    }
    let c = merge::merge(&args.parts, &args.out).map_err(|e| match e {
        MergeError::Store(mountsweep::sweep::store::StoreError::Io { .. })
        | MergeError::Unsettled { .. } => Failure::Failed(e.into()),
        other => Failure::BadInput(other.into()),
    })?;
    if c.rescans > 0 {
        note!(
            "files vanished while they were read (a shard folded its parts into its table): \
             read the folders again {} time(s)",
            c.rescans
        );
    }
    note!(
        "merged {} files: {} of {} jobs done ({} failed), {} missing; {} exact duplicates dropped",
        c.files,
        c.done,
        c.jobs,
        c.failed,
        c.missing,
        c.duplicates
    );
    if c.missing > 0 {
        let list: Vec<String> = c.missing_shards.iter().map(u64::to_string).collect();
        note!(
            "INCOMPLETE: jobs are missing from shard(s) {} (of {}); `mountsweep slurm … --missing` \
             resubmits them",
            list.join(", "),
            c.shards
        );
    }
    note!("results: {}", args.out.display());
    Ok(())
}

pub fn slurm(args: SlurmArgs) -> Result<(), Failure> {
    let file = SweepFile::load(&args.sweep).map_err(|e| Failure::BadInput(e.into()))?;
    let plan = Plan::expand(file).map_err(|e| Failure::BadInput(e.into()))?;
    let n = args.shards;
    let mut shards = Vec::new();
    for k in 0..n {
        let path = shard_path(&plan.file().name, k, n);
        let done = args.missing
            && slurm::shard_complete(&plan, k, n, &path).map_err(|e| {
                Failure::BadInput(anyhow!(
                    "{e}; delete it to run its jobs again (it is shard {k} of {n})"
                ))
            })?;
        if !done {
            shards.push(k);
        }
    }
    if shards.is_empty() {
        note!(
            "every one of the {n} shards in {} is complete: nothing to submit \
             (mountsweep merge {} --out results/{}.parquet joins them)",
            shards_dir(&plan.file().name).display(),
            shards_dir(&plan.file().name).display(),
            plan.file().name
        );
        return Ok(());
    }
    let absolute = |p: &std::path::Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let exe = std::env::current_exe().map_err(|e| Failure::Failed(e.into()))?;
    let workdir = std::env::current_dir().map_err(|e| Failure::Failed(e.into()))?;
    let options = SlurmOptions {
        shards: n,
        cpus_per_task: args.cpus_per_task,
        time: args.time,
        partition: args.partition,
        mem: args.mem,
        throttle: args.throttle,
        account: args.account,
    };
    let script = slurm::script(
        &absolute(&args.sweep),
        &plan.file().name,
        &exe,
        &workdir,
        &shards,
        &options,
    )
    .map_err(|e| Failure::BadInput(e.into()))?;
    out!("{script}");
    Ok(())
}
