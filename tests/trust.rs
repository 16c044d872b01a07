//! What the binary refuses to trust, through the binary: a lock file's name holding a planted
//! symlink (to a plain file, to a results table, dangling) for `run`, `merge` and `optimize`,
//! and hostile paths and options in the script `mountsweep slurm` prints, submitted under a
//! stub `sbatch` that records what it is given.

#![cfg(unix)]

use std::os::unix::fs::symlink;
use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{mountsweep, read, text};

/// Four short jobs without spectra.
const TINY: &str = "seed = 5\nreplicates = 2\n[set]\n\"solver.steps\" = 2000\n\
    \"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n";

fn ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

/// Asserts `out` is the refusal of the lock `lock`: exit 2, the lock named, what to do said.
fn refused_lock(out: &Output, lock: &str) {
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(lock), "the lock {lock} named in: {err}");
    assert!(err.contains("symbolic link"), "{err}");
    assert!(err.contains("remove it") && err.contains("--out"), "{err}");
}

/// A results table of `TINY` at `dir/table.parquet`, and its bytes.
fn table(dir: &Path) -> Vec<u8> {
    std::fs::write(dir.join("t.toml"), format!("name = \"t\"\n{TINY}")).unwrap();
    ok(&mountsweep(
        &["run", "t.toml", "--out", "table.parquet", "--quiet"],
        dir,
    ));
    std::fs::read(dir.join("table.parquet")).unwrap()
}

#[test]
fn run_refuses_a_lock_that_is_a_symlink_and_leaves_its_target_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let kept = table(d);
    std::fs::write(d.join("victim.txt"), "precious\n").unwrap();
    std::fs::write(d.join("lk.toml"), format!("name = \"lk\"\n{TINY}")).unwrap();
    for (lock, target) in [
        (".lk.parquet.lock", "victim.txt"),
        (".lk.parquet.lock", "table.parquet"),
    ] {
        let _ = std::fs::remove_file(d.join(lock));
        symlink(target, d.join(lock)).unwrap();
        let out = mountsweep(&["run", "lk.toml", "--out", "lk.parquet"], d);
        refused_lock(&out, lock);
        assert!(!d.join("lk.parquet").exists(), "a table was written");
    }
    assert_eq!(std::fs::read(d.join("victim.txt")).unwrap(), b"precious\n");
    assert_eq!(std::fs::read(d.join("table.parquet")).unwrap(), kept);
    // A dangling link: following it would make its target.
    std::fs::remove_file(d.join(".lk.parquet.lock")).unwrap();
    symlink("made.txt", d.join(".lk.parquet.lock")).unwrap();
    let out = mountsweep(&["run", "lk.toml", "--out", "lk.parquet"], d);
    refused_lock(&out, ".lk.parquet.lock");
    assert!(!d.join("made.txt").exists());
    // The link gone, the run goes ahead, its lock a plain file of its own.
    std::fs::remove_file(d.join(".lk.parquet.lock")).unwrap();
    ok(&mountsweep(
        &["run", "lk.toml", "--out", "lk.parquet", "--quiet"],
        d,
    ));
    assert_eq!(read(&d.join("lk.parquet")).height(), 4);
    // A finished run lets its lock go and leaves no file beside its table; so does a merge.
    assert!(std::fs::symlink_metadata(d.join(".lk.parquet.lock")).is_err());
    ok(&mountsweep(
        &["merge", "lk.parquet", "--out", "merged.parquet"],
        d,
    ));
    assert!(std::fs::symlink_metadata(d.join(".merged.parquet.lock")).is_err());
    let left: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "left beside the tables: {left:?}");
}

#[test]
fn a_run_writes_its_table_past_a_symlink_planted_under_its_temporary_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let kept = table(d);
    std::fs::write(d.join("victim.txt"), "precious\n").unwrap();
    std::fs::write(d.join("tt.toml"), format!("name = \"tt\"\n{TINY}")).unwrap();
    // The link is planted under the temporary name the run's process id gives as soon as it
    // starts: long before its jobs are done and it writes its table.
    let child = Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(["run", "tt.toml", "--out", "tt.parquet", "--quiet"])
        .current_dir(d)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let tmp = d.join(format!(".tt.parquet.tmp-{}", child.id()));
    symlink("victim.txt", &tmp).unwrap();
    let out = child.wait_with_output().unwrap();
    ok(&out);
    assert_eq!(std::fs::read(d.join("victim.txt")).unwrap(), b"precious\n");
    let table = std::fs::symlink_metadata(d.join("tt.parquet")).unwrap();
    assert!(table.file_type().is_file(), "the table is {table:?}");
    assert_eq!(read(&d.join("tt.parquet")).height(), 4);
    assert!(std::fs::symlink_metadata(&tmp).is_err(), "the link stayed");
    // And one to a table.
    let child = Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(["run", "tt.toml", "--out", "tt2.parquet", "--quiet"])
        .current_dir(d)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    symlink(
        "table.parquet",
        d.join(format!(".tt2.parquet.tmp-{}", child.id())),
    )
    .unwrap();
    ok(&child.wait_with_output().unwrap());
    assert_eq!(std::fs::read(d.join("table.parquet")).unwrap(), kept);
    assert_eq!(read(&d.join("tt2.parquet")).height(), 4);
}

#[test]
fn a_run_refuses_a_hard_link_of_a_table_as_its_lock() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let kept = table(d);
    std::fs::write(d.join("lk.toml"), format!("name = \"lk\"\n{TINY}")).unwrap();
    std::fs::hard_link(d.join("table.parquet"), d.join(".lk.parquet.lock")).unwrap();
    let out = mountsweep(&["run", "lk.toml", "--out", "lk.parquet"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(".lk.parquet.lock") && err.contains("hard links"),
        "{err}"
    );
    assert_eq!(std::fs::read(d.join("table.parquet")).unwrap(), kept);
}

#[test]
fn merge_refuses_a_lock_that_is_a_symlink_and_leaves_its_target_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let kept = table(d);
    std::fs::write(d.join("victim.txt"), "precious\n").unwrap();
    for target in ["victim.txt", "table.parquet"] {
        let _ = std::fs::remove_file(d.join(".m.parquet.lock"));
        symlink(target, d.join(".m.parquet.lock")).unwrap();
        let out = mountsweep(&["merge", "table.parquet", "--out", "m.parquet"], d);
        refused_lock(&out, ".m.parquet.lock");
        assert!(!d.join("m.parquet").exists());
    }
    assert_eq!(std::fs::read(d.join("victim.txt")).unwrap(), b"precious\n");
    assert_eq!(std::fs::read(d.join("table.parquet")).unwrap(), kept);
}

#[test]
fn optimize_refuses_a_symlinked_lock_of_its_table_or_its_validation_before_searching() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let kept = table(d);
    std::fs::write(d.join("victim.txt"), "precious\n").unwrap();
    std::fs::write(
        d.join("o.toml"),
        "name = \"o\"\nseed = 3\nreplicates = 2\n[set]\n\"solver.steps\" = 2000\n\
         \"spectral.enabled\" = false\n[optimize]\nbudget = 8\ninitial = 4\nvalidate = 2\n\
         finalists = 1\n[[factor]]\nkey = \"mounts.k1\"\nrange = [620.0, 62000.0]\n\
         scale = \"log\"\n",
    )
    .unwrap();
    for (lock, target) in [
        (".o.validate.parquet.lock", "victim.txt"),
        (".o.validate.parquet.lock", "table.parquet"),
        (".o.parquet.lock", "table.parquet"),
    ] {
        let _ = std::fs::remove_file(d.join(".o.validate.parquet.lock"));
        let _ = std::fs::remove_file(d.join(".o.parquet.lock"));
        symlink(target, d.join(lock)).unwrap();
        let out = mountsweep(&["optimize", "o.toml", "--out", "o.parquet"], d);
        refused_lock(&out, lock);
        assert!(!d.join("o.parquet").exists(), "the search ran");
    }
    assert_eq!(std::fs::read(d.join("victim.txt")).unwrap(), b"precious\n");
    assert_eq!(std::fs::read(d.join("table.parquet")).unwrap(), kept);
}

/// A stub `sbatch`: records its arguments (NUL-separated) and its standard input as
/// `$SBATCH_LOG/K.args` and `K.stdin` for its K-th call, and answers job id 1000 + K.
const STUB: &str = "#!/usr/bin/env bash\nset -eu\ni=0\n\
    while [ -e \"$SBATCH_LOG/$i.stdin\" ]; do i=$((i+1)); done\n\
    printf '%s\\0' \"$@\" > \"$SBATCH_LOG/$i.args\"\n\
    cat > \"$SBATCH_LOG/$i.stdin\"\necho \"$((1000+i));stub\"\n";

/// The arguments of an `#SBATCH` line as sbatch reads them: whitespace splits, `\` escapes
/// the next character (inside quotes too), `"` quotes, and `'` too where `single` (newer
/// sbatch), an unquoted `#` ends the line.
fn sbatch_words(line: &str, single: bool) -> Vec<String> {
    let mut words = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| c.is_whitespace()) {
            chars.next();
        }
        if chars.peek().is_none() {
            return words;
        }
        let (mut word, mut quote, mut escape) = (String::new(), None, false);
        while let Some(&c) = chars.peek() {
            if quote.is_none() && c.is_whitespace() {
                break;
            }
            chars.next();
            if escape {
                escape = false;
            } else if c == '\\' {
                escape = true;
                continue;
            } else if let Some(q) = quote {
                if c == q {
                    quote = None;
                    continue;
                }
            } else if c == '"' || (single && c == '\'') {
                quote = Some(c);
                continue;
            } else if c == '#' {
                words.push(word);
                return words;
            }
            word.push(c);
        }
        assert!(quote.is_none(), "unmatched quote in {line}");
        words.push(word);
    }
}

/// The options of a job script's `#SBATCH` lines, as both kinds of sbatch read them.
fn directives(script: &str) -> Vec<String> {
    let lines: Vec<&str> = script
        .lines()
        .filter_map(|l| l.strip_prefix("#SBATCH"))
        .collect();
    let new: Vec<String> = lines.iter().flat_map(|l| sbatch_words(l, true)).collect();
    let old: Vec<String> = lines.iter().flat_map(|l| sbatch_words(l, false)).collect();
    assert_eq!(
        new, old,
        "old and new sbatch read the lines apart:\n{script}"
    );
    new
}

/// Every file named `PWNED` under `dir`.
fn pwned(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let t = e.file_type().unwrap();
        if e.file_name() == "PWNED" {
            found.push(e.path());
        }
        if t.is_dir() {
            found.extend(pwned(&e.path()));
        }
    }
    found
}

/// Prints the Slurm script of the sweep file `file` in `work` with `options`, submits it
/// with bash under the stub sbatch, then runs the two job scripts sbatch received as Slurm
/// would (array task 0, then the merge); returns the two scripts.
fn submit(root: &Path, work: &Path, file: &str, options: &[&str]) -> (String, String) {
    let mut args = vec!["slurm", file, "--shards", "1"];
    args.extend_from_slice(options);
    let out = mountsweep(&args, work);
    ok(&out);
    let script = root.join("submit.sh");
    std::fs::write(&script, &out.stdout).unwrap();
    let stub = root.join("stub");
    std::fs::create_dir_all(&stub).unwrap();
    std::fs::write(stub.join("sbatch"), STUB).unwrap();
    std::fs::set_permissions(
        stub.join("sbatch"),
        std::os::unix::fs::PermissionsExt::from_mode(0o755),
    )
    .unwrap();
    let log = root.join("log");
    let _ = std::fs::remove_dir_all(&log);
    std::fs::create_dir_all(&log).unwrap();
    let elsewhere = root.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let path = format!(
        "{}:{}",
        stub.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let submitted = Command::new("bash")
        .arg(&script)
        .current_dir(&elsewhere)
        .env("PATH", &path)
        .env("SBATCH_LOG", &log)
        .output()
        .unwrap();
    ok(&submitted);
    assert_eq!(
        text(&submitted.stdout).trim(),
        "submitted array 1000 and merge 1001"
    );
    let args = |k: u32| std::fs::read_to_string(log.join(format!("{k}.args"))).unwrap();
    assert_eq!(args(0), "--parsable\0");
    assert_eq!(args(1), "--parsable\0--dependency=afterok:1000\0");
    assert!(!log.join("2.args").exists(), "sbatch ran a third time");
    let array = std::fs::read_to_string(log.join("0.stdin")).unwrap();
    let merge = std::fs::read_to_string(log.join("1.stdin")).unwrap();
    // The jobs as Slurm runs them: in the submission folder, task 0 of 1.
    for job in ["0.stdin", "1.stdin"] {
        let ran = Command::new("bash")
            .arg(log.join(job))
            .current_dir(work)
            .env("SLURM_ARRAY_TASK_ID", "0")
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        ok(&ran);
    }
    assert_eq!(
        pwned(root),
        Vec::<std::path::PathBuf>::new(),
        "{array}\n{merge}"
    );
    (array, merge)
}

#[test]
fn the_slurm_script_carries_hostile_names_and_options_intact_and_runs_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    // The working folder, the sweep file and so the sweep's name (its stem) all hostile.
    let work = root.join("w'k \"q\" $(touch PWNED) `touch PWNED`; touch PWNED");
    std::fs::create_dir_all(&work).unwrap();
    let stem = "s'q\"d $(touch PWNED)`touch PWNED`;touch PWNED #x\\y%A MOUNTSWEEP_ARRAY";
    let file = format!("{stem}.toml");
    std::fs::write(work.join(&file), TINY).unwrap();
    let partition = "p'q\"r $(touch PWNED) `touch PWNED`; touch PWNED #x\\y";
    let account = "MOUNTSWEEP_ARRAY";
    let time = "'; touch PWNED; '";
    let mem = "$(touch PWNED)4G";
    let (array, merge) = submit(
        root,
        &work,
        &file,
        &[
            "--partition",
            partition,
            "--account",
            account,
            "--time",
            time,
            "--mem",
            mem,
        ],
    );
    let got = directives(&array);
    for want in [
        format!("--job-name=ms-{stem}"),
        "--array=0-0".to_string(),
        format!(
            "--output=results/{}.shards/slurm-%A_%a.log",
            stem.replace('%', "%%")
        ),
        format!("--partition={partition}"),
        format!("--account={account}"),
        format!("--time={time}"),
        format!("--mem={mem}"),
    ] {
        assert!(got.contains(&want), "{want} in {got:?}\n{array}");
    }
    let got = directives(&merge);
    for want in [
        format!("--job-name=ms-{stem}-merge"),
        format!("--partition={partition}"),
        format!("--account={account}"),
    ] {
        assert!(got.contains(&want), "{want} in {got:?}\n{merge}");
    }
    // The jobs found the binary, the sweep file and the folders: the shard ran, the merge
    // wrote the sweep's table.
    let shards = work.join(format!("results/{stem}.shards"));
    assert_eq!(
        read(&shards.join(format!("{stem}-shard-0-of-1.parquet"))).height(),
        4
    );
    assert_eq!(
        read(&work.join(format!("results/{stem}.parquet"))).height(),
        4
    );
}

#[test]
fn a_sweep_named_as_the_old_delimiters_submits_as_any_other() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let work = root.join("work");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(
        work.join("MOUNTSWEEP_MERGE.toml"),
        format!("name = \"MOUNTSWEEP_ARRAY\"\n{TINY}"),
    )
    .unwrap();
    let (array, _) = submit(
        root,
        &work,
        "MOUNTSWEEP_MERGE.toml",
        &["--partition", "MOUNTSWEEP_MERGE"],
    );
    assert!(
        array.contains("#SBATCH --partition=MOUNTSWEEP_MERGE\n"),
        "{array}"
    );
    assert_eq!(
        read(&work.join("results/MOUNTSWEEP_ARRAY.parquet")).height(),
        4
    );
}

#[test]
fn slurm_refuses_control_characters_in_options_and_paths() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("g.toml"), format!("name = \"g\"\n{TINY}")).unwrap();
    let payload = "x\nMOUNTSWEEP_ARRAY\ntouch PWNED\n";
    for option in ["--partition", "--account", "--time", "--mem"] {
        for value in [payload, "a\rb", "a\tb", "a\u{1b}b"] {
            let out = mountsweep(&["slurm", "g.toml", "--shards", "2", option, value], d);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{option} {value:?}: {err}");
            assert!(
                err.contains(option) && err.contains("control character"),
                "{err}"
            );
            assert!(out.stdout.is_empty(), "a script was printed");
        }
    }
    // A sweep file whose name ends the old here-document, and a working folder likewise.
    let file = format!("a{payload}.toml");
    std::fs::write(d.join(&file), format!("name = \"g\"\n{TINY}")).unwrap();
    let out = mountsweep(&["slurm", &file, "--shards", "2"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the sweep file") && err.contains("U+000A"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    let work = d.join(format!("w{payload}"));
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(work.join("g.toml"), format!("name = \"g\"\n{TINY}")).unwrap();
    let out = mountsweep(&["slurm", "g.toml", "--shards", "2"], &work);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("the working folder"), "{err}");
    assert!(pwned(d).is_empty());
}
