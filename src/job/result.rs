//! A job's result: the heat ledger, the flux and motion statistics, the modes and the energy
//! audit, made from how the run ended and what the observers saw; and its JSON.

use serde::Serialize;
use serde_json::Value;

use super::observers::Seen;
use crate::format::hundredths;
use crate::job::assemble;
use crate::job::stats::{Curves, FluxStats, MotionStats, SnubStats};
use crate::job::trace::Trace;
use crate::model::Model;
use crate::physics::modal::{self, Modes};
use crate::physics::vehicle::TruckEnergy;
use crate::spectral::{CoherenceSummary, Conditioning};
use crate::step::{Divergence, HeatLedger, Outcome, Status};

/// The energy balance at the end of a job (J): what went in against where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyAudit {
    /// ½ q̇ᵀ M q̇ at T.
    pub kinetic_j: f64,
    /// Σ ∫₀ᵈ f_el at T: the elastic energy stored in the mounts (and their stops); about a
    /// static position, the energy above it, the static forces' work taken out
    /// (docs/physics.md §11).
    pub elastic_j: f64,
    /// Work done by the inputs: the frame's channels (the road's contacts for kind
    /// `vehicle`) and the engine's loads.
    pub input_j: f64,
    /// Kind `vehicle`: the truck's part.
    pub truck: Option<TruckAudit>,
}

/// The truck's part of a `vehicle` job's energy at T (J).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruckAudit {
    /// The frame's and wheels' kinetic energy, the suspensions' and tyres' elastic energy.
    pub stored: TruckEnergy,
    /// The road's work W_c at each contact (front-left, front-right, rear-left, rear-right).
    pub road_work_j: [f64; 4],
    /// The suspension dampers' heat H_s, summed over the corners.
    pub suspension_heat_j: f64,
}

/// The modes of kind `vehicle`'s linearised truck with the powertrain on its mounts, as
/// (frequency (Hz), damping ratio), ascending.
pub type TruckModes = Vec<(f64, f64)>;

impl EnergyAudit {
    /// Where the inputs' work is at T: the kinetic energy of every body, the elastic energy
    /// of the truck's springs and tyres, the mounts' work A(T) (`mounts_work_j`: their elastic
    /// energy and heat) and the dampers' heat. Equal to [`EnergyAudit::input_j`] up to the
    /// integrator's error.
    pub fn held_j(&self, mounts_work_j: f64) -> f64 {
        let truck = self.truck.map_or(0.0, |t| {
            t.stored.kinetic_j + t.stored.suspension_j + t.stored.tyres_j + t.suspension_heat_j
        });
        self.kinetic_j + mounts_work_j + truck
    }
}

/// The mounts at the end of a coupled run (docs/physics.md §9).
#[derive(Debug, Clone, PartialEq)]
pub struct HotMounts {
    /// Each mount's stiffness factor c(T)/c_ref at its final temperature.
    pub stiffness_factor: [f64; 4],
    /// Each mount's damping factor k(T)/k_ref at its final temperature.
    pub damping_factor: [f64; 4],
    /// The natural frequencies with the final stiffnesses (Hz, ascending).
    pub modes: Modes,
    /// Whether a mount's stiffness (`[i][0]`) or damping (`[i][1]`) was held at the floor.
    pub floored: [[bool; 2]; 4],
}

/// The result of one job.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct JobResult {
    pub status: Status,
    pub seed: u64,
    /// Steps asked for (N) and step (s).
    pub steps: u64,
    pub dt_s: f64,
    /// Wall time of the integration (s).
    pub elapsed_s: f64,
    /// The work integrals; for kind `vehicle` the torque's includes its counter-moment's on
    /// the frame.
    pub ledger: HeatLedger,
    pub flux: FluxStats,
    pub motion: MotionStats,
    /// With stops on some mount: how often and how hard they were hit.
    pub snub: Option<SnubStats>,
    pub modes: Modes,
    pub energy: EnergyAudit,
    /// Steady temperature rise per mount P_av,i/(αᵢSᵢ) (K), when the model has `[thermal]`.
    pub temperature_rise_k: Option<[f64; 4]>,
    /// Temperature rise per mount at the end of the run (K), with heat capacities.
    pub temperature_final_rise_k: Option<[f64; 4]>,
    /// The ambient temperature (°C), with `[thermal]`: rises plus this are temperatures.
    pub ambient_c: Option<f64>,
    /// With `[thermal.coupling]`: the mounts' coefficients at their final temperatures.
    pub hot: Option<HotMounts>,
    /// Partial coherence of the heat flux with the inputs, when spectral analysis is on and
    /// the job finished.
    pub coherence: Option<CoherenceSummary>,
    pub warnings: Vec<String>,
    pub trace: Option<Trace>,
    /// With [`super::JobOptions::curves`]: heat and flux against time.
    pub curves: Option<Curves>,
    /// With [`super::JobOptions::curves`] and spectral analysis: the bin frequencies (Hz) and
    /// γ²(f).
    pub spectra: Option<(Vec<f64>, Conditioning)>,
    /// Kind `vehicle`: the coupled truck's modes, which depend on the model alone.
    pub truck_modes: Option<TruckModes>,
}

/// A job's result from its outcome and what its observers saw.
pub(super) fn finish(
    model: &Model,
    seed: u64,
    outcome: &Outcome,
    seen: Seen,
    modes: Modes,
    elapsed_s: f64,
) -> JobResult {
    let mut warnings = model.warnings.clone();
    warnings.extend(divergence_warning(model, outcome.status));
    let (energy, ledger) = energy_audit(model, outcome);
    let hot = hot_mounts(model, outcome, &mut warnings);
    warnings.extend(thermal_time_warning(model));
    warnings.extend(stop_warnings(seen.snub.as_ref()));
    let t_total = model.steps as f64 * model.dt_s;
    let temperature_rise_k = model.thermal.as_ref().map(|th| {
        let by_mount = outcome.ledger.by_mount_j();
        [0, 1, 2, 3].map(|i| by_mount[i] / t_total / (th.alpha_w_m2k[i] * th.area_m2[i]))
    });
    JobResult {
        status: outcome.status,
        seed,
        steps: model.steps,
        dt_s: model.dt_s,
        elapsed_s,
        ledger,
        flux: seen.flux,
        motion: seen.motion,
        snub: seen.snub,
        modes,
        energy,
        temperature_rise_k,
        temperature_final_rise_k: match (&outcome.temperatures_c, &model.thermal) {
            (Some(t), Some(th)) => Some(t.map(|t| t - th.ambient_c)),
            _ => None,
        },
        ambient_c: model.thermal.as_ref().map(|th| th.ambient_c),
        hot,
        coherence: seen.coherence,
        warnings,
        trace: seen.trace,
        curves: seen.curves,
        spectra: seen.spectra,
        truck_modes: model
            .frame
            .vehicle()
            .and_then(|v| v.modes(model.mass_kg, &model.inertia_kg_m2, &model.mounts)),
    }
}

/// What a diverged job's warning says: when, and why.
fn divergence_warning(model: &Model, status: Status) -> Option<String> {
    let Status::Diverged { t_fail_s, why } = status else {
        return None;
    };
    // A step's time carries the sum's rounding (0.31120000000000003): shown to 0.1 µs.
    let t_fail_s = (t_fail_s * 1e7).round() / 1e7;
    Some(match why {
        Divergence::NonFinite => {
            format!("diverged at t = {t_fail_s} s: the state is not finite")
        }
        Divergence::Deformation { m } => format!(
            "diverged at t = {t_fail_s} s: a mount deformation of {m:.3e} m passed the limit \
             of {} m",
            model.divergence_limit_m
        ),
    })
}

/// The energy balance at the end of the run, and the ledger as the result reports it: for a
/// truck the torque's work includes its counter-moment's on the frame.
fn energy_audit(model: &Model, outcome: &Outcome) -> (EnergyAudit, HeatLedger) {
    let mass = modal::mass_matrix(&assemble::powertrain(model));
    let qd = nalgebra::Vector6::from_row_slice(&outcome.qd);
    let kinetic_j = 0.5 * qd.dot(&(mass * qd));
    let mut dq = [0.0; 6];
    for k in 0..6 {
        dq[k] = outcome.q[k] - outcome.frame.q0[k];
    }
    let elastic_j = model
        .mounts
        .iter()
        .map(|m| {
            let d = m.local_deformation(&dq);
            (0..3).map(|j| m.elastic_energy(j, d[j])).sum::<f64>()
        })
        .sum();
    let truck = match (&outcome.truck, model.frame.vehicle()) {
        (Some(end), Some(vehicle)) => Some(TruckAudit {
            stored: vehicle.energy_j(&end.state, end.road_m),
            road_work_j: end.ledger.road_work_j,
            suspension_heat_j: end.ledger.damper_heat_j.iter().sum(),
        }),
        _ => None,
    };
    let mut ledger = outcome.ledger;
    if let Some(end) = &outcome.truck {
        ledger.torque_work_j += end.ledger.torque_work_j;
    }
    let l = &ledger;
    let energy = EnergyAudit {
        kinetic_j,
        elastic_j,
        input_j: match &truck {
            Some(t) => t.road_work_j.iter().sum::<f64>() + l.engine_work_j + l.torque_work_j,
            None => l.input_work_j().iter().sum(),
        },
        truck,
    };
    (energy, ledger)
}

/// With `[thermal.coupling]`: the mounts' coefficients at their final temperatures and the
/// modes they give, and a warning for each coefficient the floor held.
fn hot_mounts(model: &Model, outcome: &Outcome, warnings: &mut Vec<String>) -> Option<HotMounts> {
    let temps = outcome.temperatures_c.as_ref()?;
    let coupling = assemble::coupling(model)?;
    let factors = temps.map(|t| coupling.factors(t));
    let mut hot_model = model.clone();
    for (mount, f) in hot_model.mounts.iter_mut().zip(&factors) {
        for law in &mut mount.axes {
            law.c1 *= f.stiffness;
            law.c2 *= f.stiffness;
            law.c3 *= f.stiffness;
            law.k1 *= f.damping;
            law.k2 *= f.damping;
        }
    }
    // A floor of 1 holds the cold coefficients on purpose: nothing to warn about.
    let warn = coupling.floor < 1.0;
    for (i, [s, d]) in outcome.floored.iter().enumerate().filter(|_| warn) {
        for (held, what) in [(s, "stiffness"), (d, "damping")] {
            if *held {
                warnings.push(format!(
                    "mount {}: its {what} factor reached the floor {} \
                     ([thermal.coupling] floor) and was held there: the mount ran \
                     hotter than its {what} law describes",
                    i + 1,
                    coupling.floor
                ));
            }
        }
    }
    Some(HotMounts {
        stiffness_factor: factors.map(|f| f.stiffness),
        damping_factor: factors.map(|f| f.damping),
        modes: assemble::modes(&hot_model),
        floored: outcome.floored,
    })
}

/// A warning for each mount whose stops were hit: how often and how hard.
fn stop_warnings(snub: Option<&SnubStats>) -> Vec<String> {
    let Some(snub) = snub else {
        return Vec::new();
    };
    let peaks = snub.force_peak_n();
    snub.time_frac()
        .iter()
        .enumerate()
        .filter_map(|(i, frac)| {
            let frac = frac.filter(|f| *f > 0.0)?;
            Some(format!(
                "mount {}: a stop was hit (travel limit, gap_m): in contact {} % of the time, \
                 peak stop force {} N",
                i + 1,
                hundredths(100.0 * frac),
                crate::format::sci(peaks[i].unwrap_or(0.0), 3)
            ))
        })
        .collect()
}

/// With heat capacities: a warning when the run is shorter than three of the mounts' longest
/// thermal time constant, so that the final temperatures are still far from steady.
fn thermal_time_warning(model: &Model) -> Option<String> {
    let th = model.thermal.as_ref()?;
    let c = th.heat_capacity_j_k?;
    let t_total = model.steps as f64 * model.dt_s;
    let tau_s = (0..4)
        .map(|i| c[i] / (th.alpha_w_m2k[i] * th.area_m2[i]))
        .fold(0.0f64, f64::max);
    if t_total >= 3.0 * tau_s {
        return None;
    }
    let reached = 1.0 - (-t_total / tau_s).exp();
    Some(format!(
        "the run ({t_total:.4} s) is {} thermal time constants long \
         (τ = C/(αS) = {tau_s:.4e} s): the final temperatures have reached about {} % \
         of their steady rise; run at least 3τ for temperatures near steady state",
        hundredths(t_total / tau_s),
        hundredths(100.0 * reached)
    ))
}

/// The `simulate --json` object (docs/schema.md), field by field; serialised through a
/// [`Value`], whose keys are sorted. A result number is `None` (null) when the job did not
/// finish or the number is not finite.
#[derive(Serialize)]
struct Report<'a> {
    status: &'static str,
    t_fail_s: Option<f64>,
    seed: u64,
    steps: u64,
    dt_s: f64,
    elapsed_s: f64,
    work_total_j: Option<f64>,
    heat_j: Option<f64>,
    heat_by_mount_j: [Option<f64>; 4],
    heat_by_axis_j: ByAxis,
    flux_min_w: Option<f64>,
    flux_max_w: Option<f64>,
    flux_mean_w: Option<f64>,
    flux_rms_w: Option<f64>,
    natural_frequencies_hz: [f64; 6],
    modal_energy_pct: [[f64; 6]; 6],
    deformation_peak_m: ByAxis,
    deformation_rms_m: ByAxis,
    transmitted_force_rms_n: ByAxis,
    accel_rms_m_s2: Accelerations,
    work_in_j: ByInput,
    power_in_w: ByInput,
    share_in: ByInput,
    coherence: Option<Value>,
    warnings: &'a [String],
    #[serde(skip_serializing_if = "Option::is_none")]
    temperature_rise_k: Option<[Option<f64>; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    temperature_final_rise_k: Option<[Option<f64>; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ambient_c: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    temperature_steady_c: Option<[Option<f64>; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    temperature_final_c: Option<[Option<f64>; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    vehicle: Option<VehicleReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    coupling: Option<CouplingReport>,
}

/// A quantity along the mount axes x, y, z.
#[derive(Serialize)]
struct ByAxis {
    x: Option<f64>,
    y: Option<f64>,
    z: Option<f64>,
}

/// The RMS accelerations of the frame and the powertrain, vertically (m/s²).
#[derive(Serialize)]
struct Accelerations {
    z0: Option<f64>,
    z: Option<f64>,
}

/// A quantity per input, in the order of [`crate::step::INPUTS`]; `road` (kind `vehicle`) is there
/// only for a truck, and may be null.
#[derive(Serialize)]
struct ByInput {
    x0: Option<f64>,
    y0: Option<f64>,
    z0: Option<f64>,
    roll0: Option<f64>,
    pitch0: Option<f64>,
    yaw0: Option<f64>,
    engine: Option<f64>,
    torque: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    road: Option<Option<f64>>,
}

/// Kind `vehicle`: the truck's energies at T (J) and its modes.
#[derive(Serialize)]
struct VehicleReport {
    road_work_j: ByContact,
    suspension_heat_j: Option<f64>,
    powertrain_kinetic_j: Option<f64>,
    truck_kinetic_j: Option<f64>,
    suspension_elastic_j: Option<f64>,
    tyre_elastic_j: Option<f64>,
    natural_frequencies_hz: Option<Vec<f64>>,
    damping_ratios: Option<Vec<f64>>,
}

/// A quantity per road contact, in the order of [`crate::physics::vehicle::CONTACTS`].
#[derive(Serialize)]
struct ByContact {
    fl: Option<f64>,
    fr: Option<f64>,
    rl: Option<f64>,
    rr: Option<f64>,
}

/// With `[thermal.coupling]`: the mounts' factors at their final temperatures.
#[derive(Serialize)]
struct CouplingReport {
    stiffness_factor: [Option<f64>; 4],
    damping_factor: [Option<f64>; 4],
    natural_frequencies_hot_hz: [Option<f64>; 6],
    f_z_hot_hz: Option<f64>,
    floor_reached: Option<bool>,
}

impl ByAxis {
    fn of(v: [Option<f64>; 3]) -> Self {
        let [x, y, z] = v;
        Self { x, y, z }
    }
}

impl ByInput {
    fn of(v: [Option<f64>; 8], road: Option<Option<f64>>) -> Self {
        let [x0, y0, z0, roll0, pitch0, yaw0, engine, torque] = v;
        Self {
            x0,
            y0,
            z0,
            roll0,
            pitch0,
            yaw0,
            engine,
            torque,
            road,
        }
    }
}

impl JobResult {
    pub fn is_ok(&self) -> bool {
        self.status == Status::Ok
    }

    /// A result number as the JSON reports it: none when the job did not finish (numbers from
    /// a run that did not finish are not results) or the number is not finite.
    fn num(&self, x: f64) -> Option<f64> {
        (self.is_ok() && x.is_finite()).then_some(x)
    }

    /// The `simulate --json` object, with exactly docs/schema.md's keys (and
    /// `temperature_rise_k` when the model has `[thermal]`). A diverged job's results are null:
    /// numbers from a run that did not finish are not results; so is `coherence` when spectral
    /// analysis is off.
    pub fn json(&self) -> Value {
        serde_json::to_value(self.report()).expect("a report is plain data")
    }

    fn report(&self) -> Report<'_> {
        let num = |x: f64| self.num(x);
        let by_axis = |v: [f64; 3]| ByAxis::of(v.map(num));
        let (status, t_fail_s) = match self.status {
            Status::Ok => ("ok", None),
            Status::Diverged { t_fail_s, .. } => ("diverged", Some(t_fail_s)),
        };
        let l = &self.ledger;
        let accel = self.motion.accel_rms_m_s2();
        let (work_in_j, power_in_w, share_in) = self.inputs();
        let ambient = self.ambient_c;
        Report {
            status,
            t_fail_s,
            seed: self.seed,
            steps: self.steps,
            dt_s: self.dt_s,
            elapsed_s: self.elapsed_s,
            work_total_j: num(l.work_j),
            heat_j: num(l.heat_j()),
            heat_by_mount_j: l.by_mount_j().map(num),
            heat_by_axis_j: by_axis(l.by_axis_j()),
            flux_min_w: num(self.flux.min_w),
            flux_max_w: num(self.flux.max_w),
            flux_mean_w: num(self.flux.mean_w()),
            flux_rms_w: num(self.flux.rms_w()),
            natural_frequencies_hz: self.modes.frequencies_hz,
            modal_energy_pct: self.modes.energy_pct,
            deformation_peak_m: by_axis(self.motion.deformation_peak_m()),
            deformation_rms_m: by_axis(self.motion.deformation_rms_m()),
            transmitted_force_rms_n: by_axis(self.motion.force_rms_n()),
            accel_rms_m_s2: Accelerations {
                z0: num(accel[0]),
                z: num(accel[1]),
            },
            work_in_j,
            power_in_w,
            share_in,
            coherence: self.coherence.as_ref().map(|c| c.json()),
            warnings: &self.warnings,
            temperature_rise_k: self.temperature_rise_k.map(|t| t.map(num)),
            temperature_final_rise_k: self.temperature_final_rise_k.map(|t| t.map(num)),
            ambient_c: ambient,
            temperature_steady_c: self
                .temperature_rise_k
                .zip(ambient)
                .map(|(t, a)| t.map(|x| num(a + x))),
            temperature_final_c: self
                .temperature_final_rise_k
                .zip(ambient)
                .map(|(t, a)| t.map(|x| num(a + x))),
            vehicle: self.vehicle_report(),
            coupling: self.coupling_report(),
        }
    }

    /// The work each input put in (J), its mean power (W) and its share of all the inputs'
    /// work. For a truck the road is an input and the frame's channels are not: they pass on
    /// what the road put in, so their shares are null.
    fn inputs(&self) -> (ByInput, ByInput, ByInput) {
        let num = |x: f64| self.num(x);
        let duration_s = self.steps as f64 * self.dt_s;
        let input_total = self.energy.input_j;
        let road_j: Option<f64> = self.energy.truck.map(|t| t.road_work_j.iter().sum());
        let works = self.ledger.input_work_j();
        let by_input = |v: [f64; 8], road: Option<f64>, frame_is_input: bool| {
            let mut k = 0;
            let values = v.map(|x| {
                let input = k >= 6 || frame_is_input;
                k += 1;
                if input { num(x) } else { None }
            });
            ByInput::of(values, road.map(num))
        };
        (
            by_input(works, road_j, true),
            by_input(
                works.map(|w| w / duration_s),
                road_j.map(|w| w / duration_s),
                true,
            ),
            by_input(
                works.map(|w| w / input_total),
                road_j.map(|w| w / input_total),
                self.energy.truck.is_none(),
            ),
        )
    }

    /// Kind `vehicle`'s part of the report.
    fn vehicle_report(&self) -> Option<VehicleReport> {
        let num = |x: f64| self.num(x);
        let t = self.energy.truck?;
        let [fl, fr, rl, rr] = t.road_work_j.map(num);
        let modes = self.truck_modes.as_ref();
        Some(VehicleReport {
            road_work_j: ByContact { fl, fr, rl, rr },
            suspension_heat_j: num(t.suspension_heat_j),
            powertrain_kinetic_j: num(self.energy.kinetic_j),
            truck_kinetic_j: num(t.stored.kinetic_j),
            suspension_elastic_j: num(t.stored.suspension_j),
            tyre_elastic_j: num(t.stored.tyres_j),
            natural_frequencies_hz: modes.map(|m| m.iter().map(|x| x.0).collect()),
            damping_ratios: modes.map(|m| m.iter().map(|x| x.1).collect()),
        })
    }

    /// `[thermal.coupling]`'s part of the report.
    fn coupling_report(&self) -> Option<CouplingReport> {
        let num = |x: f64| self.num(x);
        let h = self.hot.as_ref()?;
        Some(CouplingReport {
            stiffness_factor: h.stiffness_factor.map(num),
            damping_factor: h.damping_factor.map(num),
            natural_frequencies_hot_hz: h.modes.frequencies_hz.map(num),
            f_z_hot_hz: num(h.modes.vertical_hz()),
            floor_reached: self.is_ok().then(|| h.floored.iter().any(|m| m[0] || m[1])),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::AXES;
    use crate::physics::vehicle::CONTACTS;
    use crate::step::INPUTS;

    fn keys(v: &Value) -> Vec<String> {
        let mut k: Vec<String> = v.as_object().expect("an object").keys().cloned().collect();
        k.sort();
        k
    }

    fn sorted(names: &[&str]) -> Vec<String> {
        let mut k: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        k.sort();
        k
    }

    /// The report's per-axis, per-input and per-contact keys are the names the rest of the
    /// crate gives those things.
    #[test]
    fn the_reports_keys_are_the_crates_names() {
        let axes = serde_json::to_value(ByAxis::of([None; 3])).unwrap();
        assert_eq!(keys(&axes), sorted(&AXES));
        let inputs = serde_json::to_value(ByInput::of([None; 8], None)).unwrap();
        assert_eq!(keys(&inputs), sorted(&INPUTS));
        let with_road = serde_json::to_value(ByInput::of([None; 8], Some(None))).unwrap();
        assert_eq!(with_road["road"], Value::Null);
        let contacts = serde_json::to_value(ByContact {
            fl: None,
            fr: None,
            rl: None,
            rr: None,
        })
        .unwrap();
        assert_eq!(keys(&contacts), sorted(&CONTACTS));
    }
}
