//! The stored identity of a plan and of its jobs: what each hash covers, field by field, in a
//! fixed byte layout. A results table keeps these hashes, and a resumed run reuses a row only
//! when its key is one the plan makes, so nothing here may change with a Rust name or a
//! formatting trait: each layout is written out with its names as literals, and a layout that
//! changes gets a new header (`mountsweep plan\0` is the plan hash's first layout), which
//! makes every stored table of the old one foreign instead of silently different.
//!
//! Hashes are BLAKE3, given as the first 32 hex digits.

use super::SCHEMA_VERSION;
use crate::explore::sample::{LhsCriterion, Method, Sampler};
use crate::sweep::axis::Axis;
use crate::sweep::design::{Factor, OptimizeTable, Sense};
use crate::sweep::file::SeedScope;

/// The model fingerprint's format tag, hashed after the model: the crate version the layout
/// was first written for, frozen, so that a release that changes no number keeps every
/// table's fingerprint and job keys. What changes the numbers changes [`SCHEMA_VERSION`].
pub const FINGERPRINT_FORMAT: &str = "0.1.0";

pub(super) fn hex(hash: &blake3::Hash) -> String {
    hash.to_hex()[..32].to_string()
}

/// The model fingerprint: the base model with `[set]` as a model file (`model_toml`), the
/// format tag, the schema version, and the BLAKE3 of a measured signal's bytes when the model
/// reads one.
pub fn fingerprint(model_toml: &str, signal: Option<&blake3::Hash>) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep model fingerprint\0");
    h.update(model_toml.as_bytes());
    h.update(FINGERPRINT_FORMAT.as_bytes());
    h.update(&SCHEMA_VERSION.to_le_bytes());
    if let Some(signal) = signal {
        h.update(b"signal\0");
        h.update(signal.as_bytes());
    }
    hex(&h.finalize())
}

/// What a plan's hash covers besides the fingerprint.
pub(super) struct PlanInputs<'a> {
    pub fingerprint: &'a str,
    pub axes: &'a [Axis],
    /// A sampled plan's sampler and factors.
    pub sampled: Option<(&'a Sampler, &'a [Factor])>,
    /// A search's table and factors.
    pub optimize: Option<(&'a OptimizeTable, &'a [Factor])>,
    pub replicates: u32,
    pub seed: u64,
    pub seed_scope: SeedScope,
}

/// The plan hash: the fingerprint, each axis (its keys, its values by their bits), a sampled
/// plan's sampler and factors, a search's table and factors, the replicates and the seeds.
pub(super) fn plan_hash(p: &PlanInputs<'_>) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep plan\0");
    h.update(p.fingerprint.as_bytes());
    for axis in p.axes {
        for k in &axis.keys {
            h.update(k.as_bytes());
            h.update(b"\0");
        }
        for position in &axis.values {
            for v in position {
                h.update(&v.to_bits().to_le_bytes());
            }
        }
        h.update(b"\x01");
    }
    if let Some((sampler, factors)) = p.sampled {
        // The sampler's name and version: another sampler is another plan.
        h.update(sampler.id().as_bytes());
        h.update(method_text(&sampler.method()).as_bytes());
        h.update(&sampler.base_points().to_le_bytes());
        hash_factors(&mut h, factors);
    }
    if let Some((o, factors)) = p.optimize {
        h.update(b"optimize\0");
        h.update(optimize_text(o).as_bytes());
        hash_factors(&mut h, factors);
    }
    h.update(&p.replicates.to_le_bytes());
    h.update(&p.seed.to_le_bytes());
    h.update(seed_scope_name(p.seed_scope).as_bytes());
    hex(&h.finalize())
}

/// A sampling method as the plan hash writes it: its variant and options in Rust's
/// struct-literal form (`Morris { trajectories: 20, levels: 4 }`), the form the first layout
/// was written in.
fn method_text(method: &Method) -> String {
    match *method {
        Method::Sobol => "Sobol".to_string(),
        Method::Lhs { criterion } => {
            let criterion = match criterion {
                LhsCriterion::Classic => "Classic",
                LhsCriterion::Maximin => "Maximin",
            };
            format!("Lhs {{ criterion: {criterion} }}")
        }
        Method::Random => "Random".to_string(),
        Method::Saltelli { second_order } => format!("Saltelli {{ second_order: {second_order} }}"),
        Method::Morris {
            trajectories,
            levels,
        } => format!("Morris {{ trajectories: {trajectories}, levels: {levels} }}"),
    }
}

/// An `[optimize]` table as the plan hash writes it, in the same form: every option, the
/// objective quoted and escaped as a Rust string literal.
fn optimize_text(o: &OptimizeTable) -> String {
    // Every field named, so that a new option cannot be left out of the identity unseen.
    let OptimizeTable {
        objective,
        sense,
        budget,
        initial,
        validate,
        finalists,
    } = o;
    let sense = match sense {
        Sense::Minimize => "Minimize",
        Sense::Maximize => "Maximize",
    };
    format!(
        "OptimizeTable {{ objective: {}, sense: {sense}, budget: {budget}, initial: {initial}, \
         validate: {validate}, finalists: {finalists} }}",
        quoted(objective)
    )
}

/// `s` as a Rust string literal: in double quotes, with `"`, `\` and what is not printable
/// escaped as `str`'s `escape_debug` does.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            // `escape_debug` leaves a single quote alone inside a string literal.
            '\'' => out.push('\''),
            _ => out.extend(c.escape_debug()),
        }
    }
    out.push('"');
    out
}

fn seed_scope_name(scope: SeedScope) -> &'static str {
    match scope {
        SeedScope::Common => "common",
        SeedScope::Independent => "independent",
    }
}

fn hash_factors(h: &mut blake3::Hasher, factors: &[Factor]) {
    for f in factors {
        for k in &f.keys {
            h.update(k.as_bytes());
            h.update(b"\0");
        }
        h.update(&f.lo.to_bits().to_le_bytes());
        h.update(&f.hi.to_bits().to_le_bytes());
        h.update(&[f.log as u8]);
    }
}

/// Hex BLAKE3 of a design's parameters, sorted by key, values by their bits.
pub fn design_id(params: &[(String, f64)]) -> String {
    let mut sorted: Vec<&(String, f64)> = params.iter().collect();
    sorted.sort_by(|a, b| a.0.cmp(&b.0));
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep design\0");
    for (k, v) in sorted {
        h.update(k.as_bytes());
        h.update(b"=");
        h.update(&v.to_bits().to_le_bytes());
        h.update(b";");
    }
    hex(&h.finalize())
}

/// A replicate's seed: from the master seed and the replicate, and the design when seeds are
/// independent.
pub fn job_seed(master: u64, replicate: u32, design_id: Option<&str>) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep seed\0");
    h.update(&master.to_le_bytes());
    h.update(&replicate.to_le_bytes());
    if let Some(d) = design_id {
        h.update(d.as_bytes());
    }
    let bytes = h.finalize();
    u64::from_le_bytes(bytes.as_bytes()[..8].try_into().expect("eight bytes"))
}

/// Hex BLAKE3 of (model fingerprint, design, replicate, seed).
pub fn job_key(fingerprint: &str, design_id: &str, replicate: u32, seed: u64) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"mountsweep job\0");
    h.update(fingerprint.as_bytes());
    h.update(design_id.as_bytes());
    h.update(&replicate.to_le_bytes());
    h.update(&seed.to_le_bytes());
    hex(&h.finalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text of every sampling method and of an `[optimize]` table, as the first layout
    /// wrote them (then through `Debug`): pinned, so that renaming a Rust field or variant
    /// cannot change a plan hash.
    #[test]
    fn the_hashed_texts_are_the_first_layouts() {
        let cases = [
            (Method::Sobol, "Sobol"),
            (Method::Random, "Random"),
            (
                Method::Lhs {
                    criterion: LhsCriterion::Classic,
                },
                "Lhs { criterion: Classic }",
            ),
            (
                Method::Lhs {
                    criterion: LhsCriterion::Maximin,
                },
                "Lhs { criterion: Maximin }",
            ),
            (
                Method::Saltelli { second_order: true },
                "Saltelli { second_order: true }",
            ),
            (
                Method::Morris {
                    trajectories: 20,
                    levels: 4,
                },
                "Morris { trajectories: 20, levels: 4 }",
            ),
        ];
        for (method, text) in cases {
            assert_eq!(method_text(&method), text);
        }
        let o = OptimizeTable {
            objective: "heat_j".into(),
            sense: Sense::Maximize,
            ..OptimizeTable::default()
        };
        assert_eq!(
            optimize_text(&o),
            "OptimizeTable { objective: \"heat_j\", sense: Maximize, budget: 200, initial: 32, \
             validate: 16, finalists: 3 }"
        );
    }

    /// A string as `Debug` quotes it, for the names a column may have and for worse.
    #[test]
    fn quoting_is_strs_debug() {
        for s in [
            "heat_j",
            "a\"b",
            "back\\slash",
            "it's",
            "tab\there",
            "ü\u{7f}\n",
            "",
        ] {
            assert_eq!(quoted(s), format!("{s:?}"), "{s}");
        }
    }
}
