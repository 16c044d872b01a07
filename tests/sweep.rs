//! The planner: counts and values of every axis kind, and the seed and key properties, against
//! hand-worked expectations.

use std::collections::HashSet;
use std::path::Path;

use mountsweep::sweep::{Plan, SweepFile};

fn plan(text: &str) -> Plan {
    let file = SweepFile::parse(Path::new("test.toml"), text).unwrap();
    Plan::expand(file).unwrap()
}

const SHORT: &str = "[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n";

#[test]
fn every_axis_kind_expands_to_the_hand_worked_values() {
    let p = plan(&format!(
        "{SHORT}
[[axis]]
key = \"mounts.c1\"
values = [1.0e6, 1.5e6]
[[axis]]
key = \"mounts.k1\"
logspace = [10.0, 1000.0, 3]
[[axis]]
key = \"excitation.frame.amplitude\"
linspace = [0.0, 0.01, 5]
[[axis]]
zip = {{ \"engine.speed_rpm\" = [1000.0, 2000.0], \"torque.engine_torque\" = [300.0, 400.0] }}
"
    ));
    assert_eq!(p.designs(), 2 * 3 * 5 * 2);
    assert_eq!(p.jobs(), 60);
    assert_eq!(
        p.axes()[1].values,
        vec![vec![10.0], vec![100.0], vec![1000.0]]
    );
    assert_eq!(
        p.axes()[2].values,
        [0.0, 0.0025, 0.005, 0.0075, 0.01].map(|v| vec![v]).to_vec()
    );
    // Last axis fastest: design 1 is the second zip position, design 2 the second amplitude.
    let keys = p.param_keys();
    assert_eq!(
        keys,
        [
            "mounts.c1",
            "mounts.k1",
            "excitation.frame.amplitude",
            "engine.speed_rpm",
            "torque.engine_torque"
        ]
    );
    let d1: Vec<f64> = p.design_params(1).iter().map(|(_, v)| *v).collect();
    assert_eq!(d1, [1.0e6, 10.0, 0.0, 2000.0, 400.0]);
    let d2: Vec<f64> = p.design_params(2).iter().map(|(_, v)| *v).collect();
    assert_eq!(d2, [1.0e6, 10.0, 0.0025, 1000.0, 300.0]);
    let last: Vec<f64> = p.design_params(59).iter().map(|(_, v)| *v).collect();
    assert_eq!(last, [1.5e6, 1000.0, 0.01, 2000.0, 400.0]);
    // No axes: one design.
    let single = plan(&format!("replicates = 3\n{SHORT}"));
    assert_eq!((single.designs(), single.jobs()), (1, 3));
}

#[test]
fn keys_are_unique_and_seeds_common_or_independent() {
    let text = |scope: &str| {
        format!(
            "seed = 5\nreplicates = 4\nseed_scope = \"{scope}\"\n{SHORT}
[[axis]]
key = \"mounts.k1\"
values = [600.0, 700.0, 800.0]
"
        )
    };
    let common = plan(&text("common"));
    let keys: HashSet<String> = common.iter().map(|j| j.job_key).collect();
    let designs: HashSet<String> = common.iter().map(|j| j.design_id).collect();
    assert_eq!(keys.len(), 12);
    assert_eq!(designs.len(), 3);
    // Common random numbers: replicate r has one seed across designs, and replicates differ.
    for r in 0..4u64 {
        let seeds: HashSet<u64> = (0..3).map(|d| common.job(d * 4 + r).seed).collect();
        assert_eq!(seeds.len(), 1);
    }
    let per_replicate: HashSet<u64> = (0..4).map(|r| common.job(r).seed).collect();
    assert_eq!(per_replicate.len(), 4);

    let independent = plan(&text("independent"));
    let seeds: HashSet<u64> = independent.iter().map(|j| j.seed).collect();
    assert_eq!(seeds.len(), 12);
}

#[test]
fn adding_an_axis_value_leaves_every_existing_seed_and_key_alone() {
    let before = plan(&format!(
        "seed = 9\nreplicates = 2\nseed_scope = \"independent\"\n{SHORT}
[[axis]]
key = \"mounts.k1\"
values = [600.0, 800.0]
[[axis]]
key = \"mounts.c1\"
values = [1.0e6, 1.4e6]
"
    ));
    let after = plan(&format!(
        "seed = 9\nreplicates = 2\nseed_scope = \"independent\"\n{SHORT}
[[axis]]
key = \"mounts.k1\"
values = [600.0, 700.0, 800.0]
[[axis]]
key = \"mounts.c1\"
values = [1.0e6, 1.2e6, 1.4e6]
"
    ));
    assert_eq!(after.jobs(), 18);
    assert_eq!(before.fingerprint, after.fingerprint);
    assert_ne!(before.plan_hash, after.plan_hash);
    let later: Vec<_> = after.iter().collect();
    for job in before.iter() {
        let same = later
            .iter()
            .find(|j| j.params == job.params && j.replicate == job.replicate)
            .expect("every old design is in the new plan");
        assert_eq!(same.seed, job.seed);
        assert_eq!(same.design_id, job.design_id);
        assert_eq!(same.job_key, job.job_key);
    }
}

#[test]
fn the_fingerprint_follows_the_model_not_the_grid() {
    let a = plan(&format!(
        "{SHORT}\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [600.0]\n"
    ));
    let b = plan(&format!(
        "{SHORT}\"mounts.c3\" = 1.0\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [600.0]\n"
    ));
    let c = plan(&format!(
        "base = \"paper-hydraulic\"\n{SHORT}\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [600.0]\n"
    ));
    assert_ne!(a.fingerprint, b.fingerprint);
    assert_ne!(a.fingerprint, c.fingerprint);
    // Same design, other model: other job key, same design id.
    assert_eq!(a.job(0).design_id, b.job(0).design_id);
    assert_ne!(a.job(0).job_key, b.job(0).job_key);
}

#[test]
fn a_million_jobs_are_counted_and_visited_without_building_them() {
    let p = plan(&format!(
        "replicates = 10\n{SHORT}
[[axis]]
key = \"mounts.c1\"
linspace = [1.0e6, 2.0e6, 100]
[[axis]]
key = \"mounts.k1\"
logspace = [100.0, 10000.0, 1000]
"
    ));
    assert_eq!(p.jobs(), 1_000_000);
    let j = p.job(999_999);
    assert_eq!((j.design, j.replicate), (99_999, 9));
    assert_eq!(j.params[0].1, 2.0e6);
    assert_eq!(j.params[1].1, 10000.0);
    // Spot-check keys across the plan: distinct.
    let keys: HashSet<String> = (0..1_000_000)
        .step_by(997)
        .map(|i| p.job(i).job_key)
        .collect();
    assert_eq!(keys.len(), 1_000_000usize.div_ceil(997));
}
