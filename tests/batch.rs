//! The lane-batched kernel against the scalar job: every lane's numbers must be the scalar
//! path's bit for bit, on every SIMD path this CPU has, for both presets, with jobs that
//! diverge in the same batch as jobs that finish.

use mountsweep::job::Simd;
use mountsweep::job::{self, JobOptions, JobResult};
use mountsweep::model::Model;

mod common;

fn model(preset: &str, sets: &[&str]) -> Model {
    // Long enough for a few spectral segments and for the divergences below to happen.
    let mut all = vec!["solver.steps=20000", "spectral.nperseg=2048"];
    all.extend_from_slice(sets);
    common::model(preset, &all)
}

/// The result as text with every number at full precision, the wall time left out.
fn fingerprint(r: &JobResult) -> String {
    let mut json = r.json();
    json["elapsed_s"] = serde_json::Value::Null;
    let mut text = json.to_string();
    text.push_str(&format!(
        " heat={:x} work={:x} fmin={:x} fmax={:x} rms={:x} inputs={:x?}",
        r.ledger.heat_j().to_bits(),
        r.ledger.work_j.to_bits(),
        r.flux.min_w.to_bits(),
        r.flux.max_w.to_bits(),
        r.flux.rms_w().to_bits(),
        r.ledger.input_work_j().map(f64::to_bits),
    ));
    if let Some(snub) = &r.snub {
        text.push_str(&format!(
            " snub={:x?} {:x?}",
            snub.time_frac().map(|x| x.map(f64::to_bits)),
            snub.force_peak_n().map(|x| x.map(f64::to_bits)),
        ));
    }
    text
}

fn jobs(preset: &str, extra: &[&str]) -> Vec<(Model, u64)> {
    let model = |preset: &str, sets: &[&str]| {
        let all: Vec<&str> = extra.iter().chain(sets).copied().collect();
        model(preset, &all)
    };
    vec![
        (model(preset, &[]), 1),
        (model(preset, &["mounts.c1=900000"]), 2),
        // Diverges on the deformation limit partway through.
        (model(preset, &["solver.divergence_limit=0.0004"]), 3),
        (
            model(
                preset,
                &["mounts.k1=300", "excitation.frame.amplitude=0.02"],
            ),
            4,
        ),
        (model(preset, &["engine.speed_rpm=[800, 3000]"]), 5),
        (model(preset, &["mounts.c3=1e7"]), 6),
        (model(preset, &[]), 7),
        (
            model(
                preset,
                &["torque.modulation=0.3", "solver.divergence_limit=0.002"],
            ),
            8,
        ),
        (model(preset, &["mounts.c2=0"]), 9),
    ]
}

/// Each job alone on the scalar path, as fingerprints.
fn scalar_fingerprints(jobs: &[(Model, u64)]) -> Vec<String> {
    jobs.iter()
        .map(|(m, s)| fingerprint(&job::simulate(m, *s, JobOptions::default())))
        .collect()
}

/// `jobs` batched on every SIMD path equal `scalar`, job by job.
fn assert_every_path_equals(jobs: &[(Model, u64)], scalar: &[String], what: &str) {
    let refs: Vec<(&Model, u64)> = jobs.iter().map(|(m, s)| (m, *s)).collect();
    for simd in Simd::available() {
        let batched = job::run_batch_on(
            Some(simd),
            &refs,
            JobOptions::default(),
            &mut job::Workspace::default(),
        );
        assert_eq!(batched.len(), jobs.len());
        for (i, r) in batched.iter().enumerate() {
            assert_eq!(
                fingerprint(r),
                scalar[i],
                "{what}, job {i}, {} path",
                simd.name()
            );
        }
    }
}

fn check_every_path(preset: &str, extra: &[&str]) {
    let jobs = jobs(preset, extra);
    let scalar = scalar_fingerprints(&jobs);
    assert!(
        scalar.iter().any(|f| f.contains("\"diverged\"")),
        "the set must hold a diverging job"
    );
    assert!(scalar.iter().any(|f| f.contains("\"ok\"")));
    // 9 jobs: full batches and a padded last one on every width.
    assert_every_path_equals(&jobs, &scalar, preset);
}

#[test]
fn lanes_equal_the_scalar_job_bit_for_bit_classic() {
    check_every_path("paper-classic", &[]);
}

#[test]
fn lanes_equal_the_scalar_job_bit_for_bit_hydraulic() {
    check_every_path("paper-hydraulic", &[]);
}

/// Inclined mounts (docs/physics.md §2): the rotation goes into the lanes like every other
/// coefficient, each lane its own angles, and the lanes still equal the scalar job.
#[test]
fn inclined_mounts_in_lanes_equal_the_scalar_job_bit_for_bit() {
    let jobs: Vec<(Model, u64)> = (0..9)
        .map(|i| {
            // Each lane its own angle of mount 2; job 2 diverges on the deformation limit.
            let mount2 = format!("mounts.2.angles_deg=[{}, 5, 0]", -10.0 * i as f64 - 5.0);
            let mut sets = vec![
                "mounts.1.angles_deg=[30, 0, 0]",
                "mounts.3.angles_deg=[10, -20, 35]",
                mount2.as_str(),
            ];
            if i == 2 {
                sets.push("solver.divergence_limit=0.0004");
            }
            (model("paper-classic", &sets), i as u64 + 1)
        })
        .collect();
    let scalar = scalar_fingerprints(&jobs);
    assert!(scalar.iter().any(|f| f.contains("\"diverged\"")));
    assert_every_path_equals(&jobs, &scalar, "inclined");
    check_every_path(
        "paper-hydraulic",
        &[
            "mounts.2.angles_deg=[0, 0, 90]",
            "mounts.4.angles_deg=[-25, 15, 0]",
            "excitation.frame.kind=\"vehicle\"",
            "excitation.frame.road.class=\"E\"",
        ],
    );
}

/// The static position and the stops (docs/physics.md §13) go into the lanes like every other
/// coefficient, each lane its own sag, preload and gaps: the lanes still equal the scalar job,
/// with a job diverging in the batch; jobs with and without them are grouped apart.
#[test]
fn statics_and_stops_in_lanes_equal_the_scalar_job_bit_for_bit() {
    let jobs: Vec<(Model, u64)> = (0..9)
        .map(|i| {
            let c1 = format!("mounts.z.c1={}", 1.0e6 + 5.0e4 * i as f64);
            let gap = format!("mounts.gap_m={}", 0.002 + 2e-4 * i as f64);
            let mut sets = vec![
                "statics.gravity=true",
                "statics.torque=\"mean\"",
                "mounts.1.angles_deg=[30, 0, 0]",
                c1.as_str(),
                gap.as_str(),
                "mounts.stop_c1=4e6",
                "mounts.z.stop_k1=2000",
                "thermal.alpha=20",
                "thermal.area=0.02",
                "thermal.heat_capacity=50",
                "thermal.coupling.stiffness_per_k=-0.004",
            ];
            // Past the dynamic deformation, not the static one (4.3 mm at mount 1).
            if i == 2 {
                sets.push("solver.divergence_limit=0.005");
            }
            (model("paper-classic", &sets), i as u64 + 1)
        })
        .collect();
    let scalar = scalar_fingerprints(&jobs);
    assert!(scalar.iter().any(|f| f.contains("\"diverged\"")));
    assert!(scalar.iter().any(|f| f.contains("a stop was hit")));
    assert_every_path_equals(&jobs, &scalar, "statics and stops");
    check_every_path(
        "paper-hydraulic",
        &[
            "mounts.2.x.gap_m=0.001",
            "mounts.2.x.stop_c1=1e7",
            "mounts.4.gap_m=0.003",
            "mounts.4.stop_c1=2e6",
            "mounts.4.stop_k1=500",
        ],
    );
    // Mixed: some jobs with a stop on mount 3 or the weight, some without either.
    let mixed: Vec<(Model, u64)> = (0..7)
        .map(|i| {
            let sets: &[&str] = match i % 3 {
                0 => &[],
                1 => &["mounts.3.gap_m=0.002", "mounts.3.stop_c1=5e6"],
                _ => &["statics.gravity=true"],
            };
            (model("paper-classic", sets), i as u64)
        })
        .collect();
    let scalar = scalar_fingerprints(&mixed);
    let refs: Vec<(&Model, u64)> = mixed.iter().map(|(m, s)| (m, *s)).collect();
    let together = job::run_jobs(&refs, JobOptions::default(), &mut job::Workspace::default());
    for (i, r) in together.iter().enumerate() {
        assert_eq!(fingerprint(r), scalar[i], "job {i}");
    }
}

/// Jobs of different orientations (a mount inclined in some, none in others) are grouped by
/// shape and each group batched; every job is still the scalar job.
#[test]
fn mixed_orientations_are_grouped_and_equal_the_scalar_job() {
    let jobs: Vec<(Model, u64)> = (0..7)
        .map(|i| {
            let angles = match i % 3 {
                0 => "mounts.angles_deg=[0, 0, 0]",
                1 => "mounts.1.angles_deg=[0, 20, 0]",
                _ => "mounts.4.angles_deg=[15, 0, 0]",
            };
            (model("paper-classic", &[angles]), i as u64)
        })
        .collect();
    let scalar = scalar_fingerprints(&jobs);
    let refs: Vec<(&Model, u64)> = jobs.iter().map(|(m, s)| (m, *s)).collect();
    let together = job::run_jobs(&refs, JobOptions::default(), &mut job::Workspace::default());
    for (i, r) in together.iter().enumerate() {
        assert_eq!(fingerprint(r), scalar[i], "job {i}");
    }
}

/// Under a road the analysis is band-limited, and a batch's jobs share one anti-alias filter
/// fed their vectors side by side: still the scalar job's bits, with a job diverging in the
/// batch (its lane's filter column runs on, its estimator stops).
#[test]
fn band_limited_road_jobs_share_a_filter_and_equal_the_scalar_job() {
    check_every_path(
        "paper-classic",
        &[
            "excitation.frame.kind=\"road\"",
            "excitation.frame.road.class=\"E\"",
        ],
    );
}

/// The truck of kind `vehicle` is integrated with the powertrain on every path: its frame,
/// wheels, road work and dampers' heat are the scalar job's bits, a job diverging among them.
#[test]
fn vehicle_jobs_equal_the_scalar_job_bit_for_bit() {
    check_every_path(
        "paper-hydraulic",
        &[
            "excitation.frame.kind=\"vehicle\"",
            "excitation.frame.road.class=\"E\"",
        ],
    );
}

/// Trucks that differ in every corner and frame parameter, side by side: a lane that read
/// another's truck would show here.
#[test]
fn vehicle_jobs_of_different_trucks_equal_the_scalar_job() {
    let base = [
        "excitation.frame.kind=\"vehicle\"",
        "excitation.frame.road.class=\"E\"",
    ];
    let varied = [
        "excitation.frame.road.suspension_damping=9000",
        "excitation.frame.road.unsprung_mass_kg=520",
        "excitation.frame.road.tyre_stiffness=2.2e6",
        "excitation.frame.road.powertrain_position_m=2.0",
        "excitation.frame.road.frame_mass_kg=7000",
        "excitation.frame.road.frame_position_m=2.8",
        "excitation.frame.road.track_m=1.8",
        "excitation.frame.road.suspension_stiffness=4e5",
        "excitation.frame.road.speed_kmh=80",
    ];
    let mut jobs: Vec<(Model, u64)> = varied
        .iter()
        .enumerate()
        .map(|(i, set)| {
            let mut all = base.to_vec();
            all.push(set);
            (model("paper-classic", &all), 40 + i as u64)
        })
        .collect();
    let mut diverging = base.to_vec();
    diverging.push("solver.divergence_limit=0.0004");
    jobs.insert(3, (model("paper-hydraulic", &diverging), 39));
    let scalar = scalar_fingerprints(&jobs);
    assert!(scalar.iter().any(|f| f.contains("\"diverged\"")));
    assert_every_path_equals(&jobs, &scalar, "different trucks");
}

/// A batch whose last job diverges: the lanes that pad it are copies of that job and
/// diverge with it, and retiring them must not touch the estimators of jobs they are not.
#[test]
fn a_partial_batch_whose_last_job_diverges() {
    let jobs = [
        (model("paper-classic", &[]), 1),
        (
            model("paper-classic", &["solver.divergence_limit=0.0004"]),
            3,
        ),
    ];
    let scalar = scalar_fingerprints(&jobs);
    assert!(
        scalar[1].contains("\"diverged\""),
        "the last job must diverge"
    );
    assert_every_path_equals(&jobs, &scalar, "partial batch");
}

#[test]
fn heat_capacities_and_a_still_frame_batch_too() {
    let base = [
        "thermal.alpha=[20, 20, 20, 20]",
        "thermal.area=[0.01, 0.01, 0.01, 0.01]",
        "thermal.heat_capacity=[50, 60, 70, 80]",
    ];
    let with = |extra: &[&str]| {
        let sets: Vec<&str> = base.iter().chain(extra).copied().collect();
        model("paper-classic", &sets)
    };
    let jobs = [
        (with(&[]), 11),
        (with(&["excitation.frame.kind=\"none\""]), 12),
        (with(&["thermal.ambient_c=40"]), 13),
    ];
    let refs: Vec<(&Model, u64)> = jobs.iter().map(|(m, s)| (m, *s)).collect();
    // A still frame is another shape: `run` groups the jobs and keeps their order.
    for (i, r) in job::run_jobs(&refs, JobOptions::default(), &mut job::Workspace::default())
        .iter()
        .enumerate()
    {
        let scalar = job::simulate(&jobs[i].0, jobs[i].1, JobOptions::default());
        assert!(r.temperature_final_rise_k.is_some());
        assert_eq!(fingerprint(r), fingerprint(&scalar), "job {i}");
    }
    let same_shape = [&refs[0], &refs[2]].map(|r| *r);
    for simd in Simd::available() {
        for (i, r) in job::run_batch_on(
            Some(simd),
            &same_shape,
            JobOptions::default(),
            &mut job::Workspace::default(),
        )
        .iter()
        .enumerate()
        {
            let scalar = job::simulate(same_shape[i].0, same_shape[i].1, JobOptions::default());
            assert_eq!(
                fingerprint(r),
                fingerprint(&scalar),
                "job {i}, {}",
                simd.name()
            );
        }
    }
}

#[test]
fn synthesised_frames_batch_too() {
    let path = format!(
        "excitation.frame.file.path={:?}",
        concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/frame-signal.csv")
    );
    let signal = [
        "excitation.frame.kind=\"file\"",
        "excitation.frame.file.quantity=\"acceleration\"",
        "solver.steps=40000",
        path.as_str(),
    ];
    let jobs = [
        (
            model(
                "paper-classic",
                &[
                    "excitation.frame.kind=\"psd\"",
                    "excitation.frame.psd.z0=[[1.0, 0.5], [80.0, 0.5]]",
                    "excitation.frame.psd.roll0=[[2.0, 0.1], [40.0, 0.1]]",
                    "solver.steps=40000",
                ],
            ),
            21,
        ),
        (
            model(
                "paper-classic",
                &["excitation.frame.kind=\"road\"", "solver.steps=40000"],
            ),
            22,
        ),
        (
            model(
                "paper-hydraulic",
                &[
                    "excitation.frame.kind=\"road\"",
                    "solver.steps=40000",
                    "mounts.c1=2e6",
                ],
            ),
            23,
        ),
        (model("paper-classic", &signal), 24),
        (model("paper-hydraulic", &signal), 25),
    ];
    let refs: Vec<(&Model, u64)> = jobs.iter().map(|(m, s)| (m, *s)).collect();
    for (i, r) in job::run_jobs(&refs, JobOptions::default(), &mut job::Workspace::default())
        .iter()
        .enumerate()
    {
        let scalar = job::simulate(&jobs[i].0, jobs[i].1, JobOptions::default());
        assert!(scalar.is_ok());
        assert_eq!(fingerprint(r), fingerprint(&scalar), "job {i}");
    }
    for same in [[refs[1], refs[2]], [refs[3], refs[4]]] {
        for simd in Simd::available() {
            for (i, r) in job::run_batch_on(
                Some(simd),
                &same,
                JobOptions::default(),
                &mut job::Workspace::default(),
            )
            .iter()
            .enumerate()
            {
                let scalar = job::simulate(same[i].0, same[i].1, JobOptions::default());
                assert_eq!(
                    fingerprint(r),
                    fingerprint(&scalar),
                    "job {i}, {}",
                    simd.name()
                );
            }
        }
    }
}

/// Under common random numbers a sweep batches one replicate of several designs: the same
/// seed in every lane, so the frame's motion, the engine's force and the torque are the same
/// numbers in every job, and the analysis transforms and sums them once for the batch. Each
/// job is still the scalar job's bits — designs that differ in their mounts only (every input
/// shared), one diverging partway; designs that differ in the engine's speed, the torque or
/// the frame's amplitude too (those channels then not shared); under a road, whose analysis
/// is band-limited through the batch's one filter; and with cranks that ramp alike, whose
/// force the batch computes for several stage times at once.
#[test]
fn jobs_of_one_replicate_share_their_inputs_and_equal_the_scalar_job() {
    let mounts: [&[&str]; 9] = [
        &[],
        &["mounts.c1=900000"],
        &["solver.divergence_limit=0.0004"],
        &["mounts.k1=300"],
        &["mounts.c3=1e7"],
        &["mounts.c2=0"],
        &["mounts.k2=50"],
        &["mounts.c1=2e6"],
        &["mounts.k1=900"],
    ];
    let mixed: [&[&str]; 5] = [
        &[],
        &["engine.speed_rpm=[800, 3000]"],
        &["torque.modulation=0.3"],
        &["mounts.k1=300"],
        &["excitation.frame.amplitude=0.02"],
    ];
    let road = [
        "excitation.frame.kind=\"road\"",
        "excitation.frame.road.class=\"E\"",
    ];
    // Cranks that ramp alike in every lane (so the force is computed for several stage
    // times at once), their reciprocating masses differing.
    let masses: [&[&str]; 9] = [
        &[],
        &["mounts.c1=900000", "engine.reciprocating_mass=1.7"],
        &["solver.divergence_limit=0.0004"],
        &["mounts.k1=300", "engine.reciprocating_mass=3.9"],
        &["torque.modulation=0.3"],
        &["engine.crank_radius=0.07"],
        &["mounts.c2=0"],
        &["engine.rod_ratio=0.3"],
        &["mounts.k1=900"],
    ];
    let ramp = ["engine.speed_rpm=[800, 3000]"];
    for (what, sets, extra) in [
        ("mounts only", &mounts[..], &[][..]),
        ("mixed", &mixed[..], &[][..]),
        ("road", &mounts[..], &road[..]),
        ("cranks ramping alike", &masses[..], &ramp[..]),
    ] {
        let jobs: Vec<(Model, u64)> = sets
            .iter()
            .map(|s| {
                let all: Vec<&str> = extra.iter().chain(s.iter()).copied().collect();
                (model("paper-classic", &all), 11)
            })
            .collect();
        let scalar = scalar_fingerprints(&jobs);
        assert!(scalar.iter().filter(|f| f.contains("\"ok\"")).count() > 1);
        assert_every_path_equals(&jobs, &scalar, what);
    }
}

/// A batch's lanes draw their random numbers from one stream per seed, shared by the lanes
/// whose streams would draw the same numbers: lanes of a few seeds in any order, and lanes of
/// one seed whose roads (different speeds, so different synthesis bands) have drawn different
/// counts of numbers before the first step, so that their streams part. Each job is the
/// scalar job's bits on every path.
#[test]
fn lanes_of_a_few_seeds_read_their_own_streams() {
    let designs: [&[&str]; 9] = [
        &[],
        &["mounts.c1=900000"],
        &["mounts.k1=300"],
        &["torque.modulation=0.3"],
        &["mounts.c3=1e7"],
        &["mounts.c2=0"],
        &["mounts.k2=50"],
        &["mounts.c1=2e6"],
        &["mounts.k1=900"],
    ];
    let seeds = [11, 12, 11, 13, 12, 11, 11, 13, 12];
    let jobs: Vec<(Model, u64)> = designs
        .iter()
        .zip(seeds)
        .map(|(sets, seed)| (model("paper-classic", sets), seed))
        .collect();
    let scalar = scalar_fingerprints(&jobs);
    assert_every_path_equals(&jobs, &scalar, "a few seeds");

    let speeds = [30, 60, 30, 90, 60, 30, 120, 90, 60];
    let jobs: Vec<(Model, u64)> = speeds
        .iter()
        .map(|kmh| {
            let speed = format!("excitation.frame.road.speed_kmh={kmh}");
            let sets = [
                "excitation.frame.kind=\"road\"",
                "torque.modulation=0.3",
                speed.as_str(),
            ];
            (model("paper-classic", &sets), 11)
        })
        .collect();
    let scalar = scalar_fingerprints(&jobs);
    assert_every_path_equals(&jobs, &scalar, "one seed, roads of different speeds");
}

/// Jobs of one batch analysed with segments of different lengths (even and odd) and one
/// without analysis: each estimator is handed its own lane and flushed on its own.
#[test]
fn estimators_of_different_segment_lengths_share_a_batch() {
    let jobs: Vec<(Model, u64)> = [
        vec![],
        vec!["spectral.nperseg=1000"],
        vec!["spectral.nperseg=777", "mounts.k1=900"],
        vec!["spectral.enabled=false"],
        vec!["spectral.nperseg=4096"],
    ]
    .iter()
    .enumerate()
    .map(|(i, sets)| (model("paper-classic", sets), 11 + i as u64))
    .collect();
    let scalar = scalar_fingerprints(&jobs);
    assert_every_path_equals(&jobs, &scalar, "segment lengths");
}

/// Jobs of one seed whose analyses end at different band edges with no decimation (so the
/// estimators are fed together and their inputs' sums are the same): each is summarised over
/// its own bins, not with the first job's.
#[test]
fn jobs_sharing_inputs_but_not_a_band_are_summarised_each_over_its_own() {
    let sets: [&[&str]; 4] = [
        &["spectral.band_hz=4000"],
        &["spectral.band_hz=3000", "mounts.c1=900000"],
        &["mounts.k1=300"],
        &["spectral.band_hz=3000"],
    ];
    let jobs: Vec<(Model, u64)> = sets
        .iter()
        .map(|s| {
            let all: Vec<&str> = ["spectral.nperseg=1000"]
                .iter()
                .chain(*s)
                .copied()
                .collect();
            (model("paper-classic", &all), 18)
        })
        .collect();
    let scalar = scalar_fingerprints(&jobs);
    assert_every_path_equals(&jobs, &scalar, "band edges");
}

/// The firing torque (docs/physics.md §12) in lanes: harmonics at several orders on an inline
/// four (with its free force), a run-up among the jobs, and an inline six without one.
#[test]
fn firing_torque_in_lanes_equals_the_scalar_job_bit_for_bit() {
    check_every_path(
        "paper-classic",
        &[
            "torque.firing_amplitude_nm=300",
            "torque.firing_phase_rad=0.4",
            "torque.harmonics=[[1, 50, 0.3], [4, 80]]",
        ],
    );
    check_every_path(
        "paper-hydraulic",
        &["engine.cylinders=6", "torque.firing_amplitude_nm=500"],
    );
}
