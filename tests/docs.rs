//! The documentation ships with the code and keeps up with it: every results column, metadata
//! key, model key, trace column and JSON key the program writes has an entry in
//! `docs/schema.md`, and every relative link in the README and `docs/` points at a file the
//! repository ships.
//!
//! An entry is a markdown table row whose first cell names it in backticks (`| `heat_j` | …`);
//! one cell may name several (`| `heat_mount1_j` `heat_mount2_j` | …`). Entries count only
//! under their section's heading, so a JSON key is not documented by a column of that name.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use polars_io::SerReader;

mod common;
use common::{mountsweep, text};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The names in the first cell of every table row of `docs/schema.md`, by the `## ` heading
/// they stand under.
fn entries() -> BTreeMap<String, BTreeSet<String>> {
    let path = root().join("docs/schema.md");
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut section = String::new();
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            section = h.trim().to_string();
            continue;
        }
        let Some(rest) = line.strip_prefix('|') else {
            continue;
        };
        let first = rest.split('|').next().unwrap_or("");
        let names = out.entry(section.clone()).or_default();
        for (i, part) in first.split('`').enumerate() {
            if i % 2 == 1 && !part.is_empty() {
                names.insert(part.to_string());
            }
        }
    }
    out
}

/// The entries of the section whose heading starts with `heading`.
fn section<'a>(all: &'a BTreeMap<String, BTreeSet<String>>, heading: &str) -> &'a BTreeSet<String> {
    let found: Vec<_> = all.iter().filter(|(h, _)| h.starts_with(heading)).collect();
    assert_eq!(
        found.len(),
        1,
        "docs/schema.md needs one section `## {heading}…`; it has {:?}",
        all.keys().collect::<Vec<_>>()
    );
    found[0].1
}

/// Fails naming every name of `wanted` without an entry in `heading`.
fn all_documented<'a>(heading: &str, wanted: impl IntoIterator<Item = &'a str>) {
    let all = entries();
    let have = section(&all, heading);
    let missing: BTreeSet<&str> = wanted.into_iter().filter(|n| !have.contains(*n)).collect();
    assert!(
        missing.is_empty(),
        "docs/schema.md, section `{heading}`: no entry (a table row starting `| `NAME` |`) for \
         {missing:?}"
    );
}

/// A model key as the schema writes it: a mount's number as `<n>` and an axis of the mount
/// tables as `<axis>` (`mounts.2.z.k1` → `mounts.<n>.<axis>.k1`).
fn pattern(key: &str) -> String {
    let mut parts: Vec<String> = key.split('.').map(str::to_string).collect();
    if parts[0] == "mounts" {
        for p in parts.iter_mut().skip(1).take(2) {
            if ["1", "2", "3", "4"].contains(&p.as_str()) {
                *p = "<n>".into();
            } else if ["x", "y", "z"].contains(&p.as_str()) {
                *p = "<axis>".into();
            }
        }
    }
    parts.join(".")
}

#[test]
fn every_results_column_has_an_entry() {
    let mut names: Vec<&str> = mountsweep::sweep::IDENTITY.to_vec();
    names.extend(mountsweep::sweep::COLUMNS.iter().map(|c| c.name));
    // The swept parameters' columns, named by their keys.
    names.push("<key>");
    all_documented("Results table (Parquet)", names);
}

#[test]
fn every_model_key_has_an_entry() {
    let keys: BTreeSet<String> = mountsweep::model::keys::valid_keys()
        .iter()
        .map(|k| pattern(k))
        .collect();
    assert!(keys.contains("mounts.<n>.<axis>.k1") && keys.contains("body.mass"));
    all_documented("Model-file keys", keys.iter().map(String::as_str));
}

#[test]
fn every_trace_column_has_an_entry() {
    all_documented(
        "`simulate --trace`",
        mountsweep::job::TRACE_COLUMNS.iter().copied(),
    );
}

/// A short model with every optional part of the results: temperatures with heat capacities,
/// spectra, and the time-step check.
fn short_model(dir: &Path) {
    std::fs::write(
        dir.join("short.toml"),
        "[solver]\nsteps = 3000\n[spectral]\nnperseg = 1024\n\
         [thermal]\nalpha = 20.0\narea = 0.02\nheat_capacity = 600.0\n",
    )
    .unwrap();
}

fn json_keys(v: &serde_json::Value) -> Vec<String> {
    v.as_object()
        .unwrap_or_else(|| panic!("an object: {v}"))
        .keys()
        .cloned()
        .collect()
}

#[test]
fn every_simulate_json_key_has_an_entry() {
    let dir = tempfile::tempdir().unwrap();
    short_model(dir.path());
    let out = mountsweep(
        &["simulate", "--model", "short.toml", "--check-dt", "--json"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut keys = json_keys(&j);
    for (outer, inner) in [("coherence", &j["coherence"]), ("dt_check", &j["dt_check"])] {
        keys.extend(json_keys(inner).into_iter().map(|k| format!("{outer}.{k}")));
    }
    all_documented("`simulate --json`", keys.iter().map(String::as_str));
}

/// A sweep of four short jobs, run, in `dir`: its table and its file's name.
fn small_table(dir: &Path) -> (&'static str, &'static str) {
    std::fs::write(
        dir.join("small.toml"),
        "name = \"small\"\nreplicates = 2\n[set]\n\"solver.steps\" = 2000\n\
         \"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n\
         [[axis]]\nkey = \"excitation.frame.amplitude\"\nvalues = [0.005, 0.01]\n",
    )
    .unwrap();
    let out = mountsweep(&["run", "small.toml", "--quiet"], dir);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    ("results/small.parquet", "small.toml")
}

#[test]
fn every_rank_json_key_has_an_entry() {
    let dir = tempfile::tempdir().unwrap();
    let (table, _) = small_table(dir.path());
    let metrics: BTreeSet<&str> = mountsweep::sweep::COLUMNS
        .iter()
        .map(|c| c.name)
        .chain(mountsweep::rank::DERIVED)
        .collect();
    let mut keys = BTreeSet::new();
    for extra in [
        &["--fz-band", "9,11"][..],
        &[
            "--scenario",
            "excitation.frame.amplitude",
            "--aggregate",
            "worst",
        ][..],
    ] {
        let mut args = vec!["rank", table, "--json"];
        args.extend(extra);
        let out = mountsweep(&args, dir.path());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        keys.extend(json_keys(&j));
        for d in j["designs"].as_array().unwrap() {
            // A design's metrics are the table's columns, documented there.
            for k in json_keys(d)
                .into_iter()
                .filter(|k| !metrics.contains(k.as_str()))
            {
                keys.insert(format!("designs[].{k}"));
            }
            keys.extend(
                json_keys(&d["heat_j"])
                    .into_iter()
                    .map(|k| format!("<metric>.{k}")),
            );
            for v in d["violations"].as_array().unwrap() {
                keys.extend(
                    json_keys(v)
                        .into_iter()
                        .map(|k| format!("violations[].{k}")),
                );
            }
            if d["vs_first"].is_object() {
                keys.extend(
                    json_keys(&d["vs_first"])
                        .into_iter()
                        .map(|k| format!("vs_first.{k}")),
                );
            }
            for s in d["scenarios"].as_array().into_iter().flatten() {
                for k in json_keys(s)
                    .into_iter()
                    .filter(|k| !metrics.contains(k.as_str()))
                {
                    keys.insert(format!("scenarios[].{k}"));
                }
            }
        }
    }
    assert!(keys.contains("designs[].params") && keys.contains("scenarios[].params"));
    all_documented("`rank --json`", keys.iter().map(String::as_str));
}

#[test]
fn every_metadata_key_and_show_json_key_has_an_entry() {
    let dir = tempfile::tempdir().unwrap();
    let (table, _) = small_table(dir.path());
    // The keys the table really carries (not the Arrow schema the Parquet writer adds), and
    // those the store may write.
    let file = std::fs::File::open(dir.path().join(table)).unwrap();
    let mut reader = polars_io::parquet::read::ParquetReader::new(file);
    let written: Vec<String> = reader
        .get_metadata()
        .map(|m| m.key_value_metadata().clone().unwrap_or_default())
        .unwrap()
        .into_iter()
        .map(|kv| kv.key)
        .filter(|k| !k.starts_with("ARROW:"))
        .collect();
    assert!(written.iter().any(|k| k == "model_toml"));
    let mut keys: BTreeSet<String> = written.into_iter().collect();
    keys.extend(
        mountsweep::sweep::store::META_KEYS
            .iter()
            .map(|k| k.to_string()),
    );
    all_documented("Results table metadata", keys.iter().map(String::as_str));

    let out = mountsweep(&["show", table, "--json"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    all_documented("`show --json`", json_keys(&j).iter().map(String::as_str));
}

/// The targets of the inline links and images `](target)` of a markdown text, outside code.
fn links(doc: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut fenced = false;
    for line in doc.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        // Indented code blocks are commands, not links.
        if fenced || line.starts_with("    ") {
            continue;
        }
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let end = after.find(')').unwrap_or(after.len());
            let target = after[..end].split_whitespace().next().unwrap_or("");
            out.push(target.to_string());
            rest = &after[end..];
        }
    }
    out
}

/// The anchors of a markdown text's headings, as GitHub makes them: lower case, punctuation
/// but `-` and `_` dropped, spaces as `-`.
fn anchors(doc: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut fenced = false;
    for line in doc.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        let Some(title) = line.strip_prefix('#').filter(|_| !fenced) else {
            continue;
        };
        let slug: String = title
            .trim_start_matches('#')
            .trim()
            .to_lowercase()
            .chars()
            .filter_map(|c| match c {
                ' ' => Some('-'),
                c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
                _ => None,
            })
            .collect();
        out.insert(slug);
    }
    out
}

/// Whether git says `path` is ignored (a file the repository does not ship); false where git
/// cannot tell (no git, not a checkout).
fn ignored_by_git(path: &Path) -> bool {
    std::process::Command::new("git")
        .args(["check-ignore", "-q"])
        .arg(path)
        .current_dir(root())
        .status()
        .is_ok_and(|s| s.code() == Some(0))
}

#[test]
fn every_relative_link_points_at_a_file_the_repository_ships() {
    let mut docs = vec![root().join("README.md")];
    let mut in_docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    in_docs.sort();
    assert!(
        in_docs.iter().any(|p| p.ends_with("physics.md"))
            && in_docs.iter().any(|p| p.ends_with("schema.md")),
        "docs/ holds physics.md and schema.md"
    );
    docs.extend(in_docs);
    let mut broken = Vec::new();
    let mut checked = 0;
    for doc in &docs {
        let body = std::fs::read_to_string(doc).unwrap();
        for target in links(&body) {
            if let Some(anchor) = target.strip_prefix('#') {
                if !anchors(&body).contains(anchor) {
                    broken.push(format!("{}: ({target}): no such heading", doc.display()));
                }
                continue;
            }
            if target.is_empty()
                || target.starts_with("http://")
                || target.starts_with("https://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
            let path = doc.parent().unwrap().join(file);
            checked += 1;
            if !path.exists() || ignored_by_git(&path) {
                broken.push(format!("{}: ({target})", doc.display()));
            } else if !anchor.is_empty()
                && path.extension().is_some_and(|e| e == "md")
                && !anchors(&std::fs::read_to_string(&path).unwrap()).contains(anchor)
            {
                broken.push(format!("{}: ({target}): no such heading", doc.display()));
            }
        }
    }
    assert!(checked >= 5, "only {checked} relative links found");
    assert!(
        broken.is_empty(),
        "links to files the repository does not ship: {broken:#?}"
    );
    // The README links to both documents.
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for doc in ["docs/physics.md", "docs/schema.md"] {
        assert!(
            links(&readme).iter().any(|l| l.starts_with(doc)),
            "the README links to {doc}"
        );
    }
}

#[test]
fn the_link_finder_finds_links_and_skips_code() {
    let doc = "see [a](docs/a.md#x) and ![p](b.png)\n```\n[c](nope.md)\n```\n    [d](no.md)\n";
    assert_eq!(links(doc), ["docs/a.md#x", "b.png"]);
    let headings = anchors("# A b\n## 5. Heat (eqs 38–41)\n## `simulate --json`\n```\n# no\n```\n");
    assert_eq!(
        headings.into_iter().collect::<Vec<_>>(),
        ["5-heat-eqs-3841", "a-b", "simulate---json"]
    );
}
