//! One row of the results table: a job's identity and its reduced result (docs/schema.md
//! "Results table").

use crate::job::{JobResult, Status};
use crate::physics::modal::Modes;

/// One result column of the table (f64, null when absent): its name, unit and meaning, and how
/// it is read from a job's result. [`COLUMNS`] is the one list of them, in table order, so a
/// column cannot be misordered or left without a reader.
#[derive(Debug, Clone, Copy)]
pub struct ResultColumn {
    pub name: &'static str,
    /// SI unit ("" for a ratio).
    pub unit: &'static str,
    /// What it is, in a sentence.
    pub doc: &'static str,
    /// Whether the value holds for a diverged job too (the modes do not depend on the run).
    pub always: bool,
    /// Whether it measures the design (what `rank`, its limits and the searches judge by);
    /// `t_fail_s`, when a job diverged, does not.
    pub metric: bool,
    read: Read,
}

/// Where a column's value comes from: the job's result, or the modal analysis alone (which a
/// search can judge before it runs any job).
#[derive(Debug, Clone, Copy)]
enum Read {
    Job(fn(&JobResult) -> Option<f64>),
    Modes(fn(&Modes) -> Option<f64>),
}

impl ResultColumn {
    /// The column's value for a job: none for a diverged job unless it holds [`always`](Self::always),
    /// and none where it is not finite.
    pub fn value(&self, r: &JobResult) -> Option<f64> {
        if !self.always && !r.is_ok() {
            return None;
        }
        match self.read {
            Read::Job(read) => read(r),
            Read::Modes(read) => read(&r.modes),
        }
        .filter(|x| x.is_finite())
    }

    /// Whether the column is a function of the design's modal analysis alone.
    pub fn is_modal(&self) -> bool {
        matches!(self.read, Read::Modes(_))
    }

    /// The column's value from `modes`, for a column that [is modal](Self::is_modal) (None
    /// for the others, and where the value is absent or not finite).
    pub fn modal_value(&self, modes: &Modes) -> Option<f64> {
        match self.read {
            Read::Job(_) => None,
            Read::Modes(read) => read(modes).filter(|x| x.is_finite()),
        }
    }
}

const fn column(
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    read: fn(&JobResult) -> Option<f64>,
) -> ResultColumn {
    ResultColumn {
        name,
        unit,
        doc,
        always: false,
        metric: true,
        read: Read::Job(read),
    }
}

const fn modal(
    name: &'static str,
    doc: &'static str,
    read: fn(&Modes) -> Option<f64>,
) -> ResultColumn {
    design(name, "Hz", doc, read)
}

/// A column of the design alone (the modal analysis), so it holds for a diverged job too.
const fn design(
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    read: fn(&Modes) -> Option<f64>,
) -> ResultColumn {
    ResultColumn {
        name,
        unit,
        doc,
        always: true,
        metric: true,
        read: Read::Modes(read),
    }
}

fn largest(v: [f64; 4]) -> f64 {
    v.into_iter().fold(f64::NEG_INFINITY, f64::max)
}

fn smallest(v: [f64; 4]) -> f64 {
    v.into_iter().fold(f64::INFINITY, f64::min)
}

fn coherence(r: &JobResult, input: usize) -> Option<f64> {
    r.coherence.as_ref()?.partial[input].map(|p| p.rms)
}

/// The result columns after the parameters, in table order: docs/schema.md's, then `f_z_hz`
/// (the paper's 9–11 Hz vertical resonance) and `temp_rise_max_k` for the design limits of
/// `rank`, then each mount's steady rise and, with heat capacities, its rise at the end, then
/// the layout's modal measures (each coordinate's mode and decoupling, the torque-roll axis,
/// the elastic centre), the static position and the stops' hits, then `t_fail_s`, when a diverged job stopped (so `rank` can say when).
pub const COLUMNS: &[ResultColumn] = &[
    column(
        "work_total_j",
        "J",
        "mechanical work into the mounts A(T) = ∫P dt, elastic and damping (paper eq 38)",
        |r| Some(r.ledger.work_j),
    ),
    column(
        "heat_j",
        "J",
        "heat: work of the damping forces A_d(T), summed over mounts and axes",
        |r| Some(r.ledger.heat_j()),
    ),
    column("heat_mount1_j", "J", "heat of mount 1", |r| {
        Some(r.ledger.by_mount_j()[0])
    }),
    column("heat_mount2_j", "J", "heat of mount 2", |r| {
        Some(r.ledger.by_mount_j()[1])
    }),
    column("heat_mount3_j", "J", "heat of mount 3", |r| {
        Some(r.ledger.by_mount_j()[2])
    }),
    column("heat_mount4_j", "J", "heat of mount 4", |r| {
        Some(r.ledger.by_mount_j()[3])
    }),
    column("heat_x_j", "J", "heat along the mounts' x axes", |r| {
        Some(r.ledger.by_axis_j()[0])
    }),
    column("heat_y_j", "J", "heat along the mounts' y axes", |r| {
        Some(r.ledger.by_axis_j()[1])
    }),
    column("heat_z_j", "J", "heat along the mounts' z axes", |r| {
        Some(r.ledger.by_axis_j()[2])
    }),
    column(
        "flux_min_w",
        "W",
        "smallest heat flux P(tₙ) over the samples",
        |r| Some(r.flux.min_w),
    ),
    column("flux_max_w", "W", "largest heat flux P(tₙ)", |r| {
        Some(r.flux.max_w)
    }),
    column("flux_mean_w", "W", "mean heat flux P(tₙ)", |r| {
        Some(r.flux.mean_w())
    }),
    column("flux_rms_w", "W", "RMS of the heat flux P(tₙ)", |r| {
        Some(r.flux.rms_w())
    }),
    column(
        "coh_rms_x0",
        "",
        "RMS over frequency of the partial coherence of the flux with frame x₀",
        |r| coherence(r, 0),
    ),
    column("coh_rms_y0", "", "likewise with frame y₀", |r| {
        coherence(r, 1)
    }),
    column("coh_rms_z0", "", "likewise with frame z₀", |r| {
        coherence(r, 2)
    }),
    column("coh_rms_roll0", "", "likewise with frame roll φ₀", |r| {
        coherence(r, 3)
    }),
    column(
        "coh_rms_pitch0",
        "",
        "likewise with frame pitch θ₀",
        |r| coherence(r, 4),
    ),
    column("coh_rms_yaw0", "", "likewise with frame yaw ψ₀", |r| {
        coherence(r, 5)
    }),
    column(
        "coh_rms_f_in",
        "",
        "likewise with the engine's inertial force F_in",
        |r| coherence(r, 6),
    ),
    column(
        "coh_rms_torque",
        "",
        "likewise with the drive torque M",
        |r| coherence(r, 7),
    ),
    column(
        "coh_rms_multiple",
        "",
        "RMS over frequency of the multiple coherence of the flux with all eight inputs",
        |r| r.coherence.as_ref()?.multiple.map(|p| p.rms),
    ),
    modal(
        "f1_hz",
        "lowest natural frequency of the linearised system",
        |m| Some(m.frequencies_hz[0]),
    ),
    modal("f2_hz", "second natural frequency", |m| {
        Some(m.frequencies_hz[1])
    }),
    modal("f3_hz", "third natural frequency", |m| {
        Some(m.frequencies_hz[2])
    }),
    modal("f4_hz", "fourth natural frequency", |m| {
        Some(m.frequencies_hz[3])
    }),
    modal("f5_hz", "fifth natural frequency", |m| {
        Some(m.frequencies_hz[4])
    }),
    modal("f6_hz", "highest natural frequency", |m| {
        Some(m.frequencies_hz[5])
    }),
    column(
        "deform_peak_x_m",
        "m",
        "largest |deformation| along x over mounts and samples",
        |r| Some(r.motion.deformation_peak_m()[0]),
    ),
    column(
        "deform_peak_y_m",
        "m",
        "largest |deformation| along y",
        |r| Some(r.motion.deformation_peak_m()[1]),
    ),
    column(
        "deform_peak_z_m",
        "m",
        "largest |deformation| along z",
        |r| Some(r.motion.deformation_peak_m()[2]),
    ),
    column(
        "deform_rms_x_m",
        "m",
        "RMS over the samples of the deformation along x, the largest over the four mounts",
        |r| Some(r.motion.deformation_rms_m()[0]),
    ),
    column("deform_rms_y_m", "m", "likewise along y", |r| {
        Some(r.motion.deformation_rms_m()[1])
    }),
    column("deform_rms_z_m", "m", "likewise along z", |r| {
        Some(r.motion.deformation_rms_m()[2])
    }),
    column(
        "force_rms_x_n",
        "N",
        "RMS of the total force transmitted to the frame along x",
        |r| Some(r.motion.force_rms_n()[0]),
    ),
    column("force_rms_y_n", "N", "likewise along y", |r| {
        Some(r.motion.force_rms_n()[1])
    }),
    column("force_rms_z_n", "N", "likewise along z", |r| {
        Some(r.motion.force_rms_n()[2])
    }),
    column(
        "accel_rms_z0_m_s2",
        "m/s²",
        "RMS of the frame's vertical acceleration at the powertrain's C, z̈₀",
        |r| Some(r.motion.accel_rms_m_s2()[0]),
    ),
    column(
        "accel_rms_z_m_s2",
        "m/s²",
        "RMS of the powertrain's vertical acceleration at C, z̈",
        |r| Some(r.motion.accel_rms_m_s2()[1]),
    ),
    column(
        "work_in_x0_j",
        "J",
        "work the frame's x₀ channel put into the system, ∫ (Q_mounts)ₓ ẋ₀ dt (docs/physics.md §8; can be negative)",
        |r| Some(r.ledger.input_work_j()[0]),
    ),
    column(
        "work_in_y0_j",
        "J",
        "likewise of the frame's y₀ channel",
        |r| Some(r.ledger.input_work_j()[1]),
    ),
    column(
        "work_in_z0_j",
        "J",
        "likewise of the frame's z₀ channel",
        |r| Some(r.ledger.input_work_j()[2]),
    ),
    column(
        "work_in_roll0_j",
        "J",
        "likewise of the frame's roll φ₀ channel",
        |r| Some(r.ledger.input_work_j()[3]),
    ),
    column(
        "work_in_pitch0_j",
        "J",
        "likewise of the frame's pitch θ₀ channel",
        |r| Some(r.ledger.input_work_j()[4]),
    ),
    column(
        "work_in_yaw0_j",
        "J",
        "likewise of the frame's yaw ψ₀ channel",
        |r| Some(r.ledger.input_work_j()[5]),
    ),
    column(
        "work_in_engine_j",
        "J",
        "work of the engine's second-order inertial force, ∫ Q_engine·q̇ dt",
        |r| Some(r.ledger.input_work_j()[6]),
    ),
    column(
        "work_in_torque_j",
        "J",
        "work of the drive torque, ∫ Q_torque·q̇ dt",
        |r| Some(r.ledger.input_work_j()[7]),
    ),
    column(
        "work_in_road_j",
        "J",
        "work of the road at the four tyre contacts, Σ ∫ F_t ṙ dt (kind vehicle only)",
        |r| Some(r.energy.truck?.road_work_j.iter().sum()),
    ),
    column(
        "heat_suspension_j",
        "J",
        "heat of the four suspension dampers, Σ ∫ c_s (ż_u − ż_c)² dt (kind vehicle only)",
        |r| Some(r.energy.truck?.suspension_heat_j),
    ),
    modal(
        "f_z_hz",
        "natural frequency of the mode with the most of its kinetic energy in z",
        |m| Some(m.vertical_hz()),
    ),
    column(
        "temp_rise_max_k",
        "K",
        "largest steady temperature rise of a mount P_av,i/(αᵢSᵢ) (null without [thermal])",
        |r| r.temperature_rise_k.map(largest),
    ),
    column(
        "temp_rise_mount1_k",
        "K",
        "steady temperature rise of mount 1",
        |r| r.temperature_rise_k.map(|t| t[0]),
    ),
    column(
        "temp_rise_mount2_k",
        "K",
        "steady temperature rise of mount 2",
        |r| r.temperature_rise_k.map(|t| t[1]),
    ),
    column(
        "temp_rise_mount3_k",
        "K",
        "steady temperature rise of mount 3",
        |r| r.temperature_rise_k.map(|t| t[2]),
    ),
    column(
        "temp_rise_mount4_k",
        "K",
        "steady temperature rise of mount 4",
        |r| r.temperature_rise_k.map(|t| t[3]),
    ),
    column(
        "temp_final_mount1_k",
        "K",
        "temperature rise of mount 1 at the end of the run (with heat capacities)",
        |r| r.temperature_final_rise_k.map(|t| t[0]),
    ),
    column("temp_final_mount2_k", "K", "likewise of mount 2", |r| {
        r.temperature_final_rise_k.map(|t| t[1])
    }),
    column("temp_final_mount3_k", "K", "likewise of mount 3", |r| {
        r.temperature_final_rise_k.map(|t| t[2])
    }),
    column("temp_final_mount4_k", "K", "likewise of mount 4", |r| {
        r.temperature_final_rise_k.map(|t| t[3])
    }),
    column(
        "temp_steady_max_c",
        "°C",
        "hottest mount's steady temperature, ambient + temp_rise_max_k (null without [thermal])",
        |r| Some(r.ambient_c? + largest(r.temperature_rise_k?)),
    ),
    column(
        "temp_final_max_c",
        "°C",
        "hottest mount's temperature at the end of the run, ambient + rise (with heat capacities)",
        |r| Some(r.ambient_c? + largest(r.temperature_final_rise_k?)),
    ),
    column(
        "f_z_hot_hz",
        "Hz",
        "f_z_hz with each mount's stiffness at its final temperature ([thermal.coupling] only)",
        |r| Some(r.hot.as_ref()?.modes.vertical_hz()),
    ),
    column(
        "stiffness_factor_min",
        "",
        "smallest stiffness factor c(T)/c_ref over the mounts at the end ([thermal.coupling] only)",
        |r| Some(smallest(r.hot.as_ref()?.stiffness_factor)),
    ),
    column(
        "damping_factor_min",
        "",
        "smallest damping factor k(T)/k_ref over the mounts at the end ([thermal.coupling] only)",
        |r| Some(smallest(r.hot.as_ref()?.damping_factor)),
    ),
    modal("f_x_hz", "natural frequency of the mode x dominates", |m| {
        Some(m.frequency_of(0))
    }),
    modal("f_y_hz", "natural frequency of the mode y dominates", |m| {
        Some(m.frequency_of(1))
    }),
    modal(
        "f_roll_hz",
        "natural frequency of the mode roll dominates",
        |m| Some(m.frequency_of(3)),
    ),
    modal(
        "f_pitch_hz",
        "natural frequency of the mode pitch dominates",
        |m| Some(m.frequency_of(4)),
    ),
    modal(
        "f_yaw_hz",
        "natural frequency of the mode yaw dominates",
        |m| Some(m.frequency_of(5)),
    ),
    design(
        "decoupling_x_pct",
        "%",
        "x's share of the kinetic energy of the mode it dominates (100: a pure mode)",
        |m| Some(m.decoupling_pct(0)),
    ),
    design("decoupling_y_pct", "%", "likewise for y", |m| {
        Some(m.decoupling_pct(1))
    }),
    design("decoupling_z_pct", "%", "likewise for z", |m| {
        Some(m.decoupling_pct(2))
    }),
    design("decoupling_roll_pct", "%", "likewise for roll", |m| {
        Some(m.decoupling_pct(3))
    }),
    design("decoupling_pitch_pct", "%", "likewise for pitch", |m| {
        Some(m.decoupling_pct(4))
    }),
    design("decoupling_yaw_pct", "%", "likewise for yaw", |m| {
        Some(m.decoupling_pct(5))
    }),
    design(
        "decoupling_min_pct",
        "%",
        "the smallest of the six decouplings",
        |m| Some(m.decoupling_min_pct()),
    ),
    design(
        "tra_roll_angle_deg",
        "°",
        "angle between the torque-roll axis I⁻¹n/|I⁻¹n| and the roll mode's rotation axis",
        |m| Some(m.tra_roll_angle_deg()),
    ),
    design(
        "elastic_centre_x_m",
        "m",
        "x of the elastic centre, where a force translates without turning (null where none)",
        |m| m.elastic_centre_m.map(|p| p[0]),
    ),
    design("elastic_centre_y_m", "m", "likewise y", |m| {
        m.elastic_centre_m.map(|p| p[1])
    }),
    design("elastic_centre_z_m", "m", "likewise z", |m| {
        m.elastic_centre_m.map(|p| p[2])
    }),
    design(
        "static_disp_x_m",
        "m",
        "the static position's displacement of C along x (docs/physics.md §13; null without [statics])",
        |m| m.statics.map(|s| s.q[0]),
    ),
    design("static_disp_y_m", "m", "likewise along y", |m| {
        m.statics.map(|s| s.q[1])
    }),
    design("static_disp_z_m", "m", "likewise along z", |m| {
        m.statics.map(|s| s.q[2])
    }),
    design(
        "static_rot_x_rad",
        "rad",
        "the static position's rotation about x (roll; null without [statics])",
        |m| m.statics.map(|s| s.q[3]),
    ),
    design("static_rot_y_rad", "rad", "likewise about y", |m| {
        m.statics.map(|s| s.q[4])
    }),
    design("static_rot_z_rad", "rad", "likewise about z", |m| {
        m.statics.map(|s| s.q[5])
    }),
    design(
        "static_force_1_x_n",
        "N",
        "mount 1's static elastic force along its own x (u) axis, as the frame receives it (null without [statics])",
        |m| m.statics.map(|s| s.mounts[0].force_n[0]),
    ),
    design(
        "static_force_1_y_n",
        "N",
        "likewise of mount 1 along its own y axis",
        |m| m.statics.map(|s| s.mounts[0].force_n[1]),
    ),
    design(
        "static_force_1_z_n",
        "N",
        "likewise of mount 1 along its own z axis",
        |m| m.statics.map(|s| s.mounts[0].force_n[2]),
    ),
    design(
        "static_force_2_x_n",
        "N",
        "likewise of mount 2 along its own x axis",
        |m| m.statics.map(|s| s.mounts[1].force_n[0]),
    ),
    design(
        "static_force_2_y_n",
        "N",
        "likewise of mount 2 along its own y axis",
        |m| m.statics.map(|s| s.mounts[1].force_n[1]),
    ),
    design(
        "static_force_2_z_n",
        "N",
        "likewise of mount 2 along its own z axis",
        |m| m.statics.map(|s| s.mounts[1].force_n[2]),
    ),
    design(
        "static_force_3_x_n",
        "N",
        "likewise of mount 3 along its own x axis",
        |m| m.statics.map(|s| s.mounts[2].force_n[0]),
    ),
    design(
        "static_force_3_y_n",
        "N",
        "likewise of mount 3 along its own y axis",
        |m| m.statics.map(|s| s.mounts[2].force_n[1]),
    ),
    design(
        "static_force_3_z_n",
        "N",
        "likewise of mount 3 along its own z axis",
        |m| m.statics.map(|s| s.mounts[2].force_n[2]),
    ),
    design(
        "static_force_4_x_n",
        "N",
        "likewise of mount 4 along its own x axis",
        |m| m.statics.map(|s| s.mounts[3].force_n[0]),
    ),
    design(
        "static_force_4_y_n",
        "N",
        "likewise of mount 4 along its own y axis",
        |m| m.statics.map(|s| s.mounts[3].force_n[1]),
    ),
    design(
        "static_force_4_z_n",
        "N",
        "likewise of mount 4 along its own z axis",
        |m| m.statics.map(|s| s.mounts[3].force_n[2]),
    ),
    column(
        "snub_time_frac_1",
        "",
        "share of the samples at which a stop of mount 1 was in contact (null for a mount without stops)",
        |r| r.snub.as_ref()?.time_frac()[0],
    ),
    column("snub_time_frac_2", "", "likewise for mount 2", |r| {
        r.snub.as_ref()?.time_frac()[1]
    }),
    column("snub_time_frac_3", "", "likewise for mount 3", |r| {
        r.snub.as_ref()?.time_frac()[2]
    }),
    column("snub_time_frac_4", "", "likewise for mount 4", |r| {
        r.snub.as_ref()?.time_frac()[3]
    }),
    column(
        "snub_force_peak_1_n",
        "N",
        "largest force of a stop of mount 1 over the samples (null for a mount without stops)",
        |r| r.snub.as_ref()?.force_peak_n()[0],
    ),
    column("snub_force_peak_2_n", "N", "likewise for mount 2", |r| {
        r.snub.as_ref()?.force_peak_n()[1]
    }),
    column("snub_force_peak_3_n", "N", "likewise for mount 3", |r| {
        r.snub.as_ref()?.force_peak_n()[2]
    }),
    column("snub_force_peak_4_n", "N", "likewise for mount 4", |r| {
        r.snub.as_ref()?.force_peak_n()[3]
    }),
    ResultColumn {
        name: "t_fail_s",
        unit: "s",
        doc: "the simulated time at which a diverged job stopped (null for ok and error rows)",
        always: true,
        metric: false,
        read: Read::Job(|r| match r.status {
            Status::Diverged { t_fail_s, .. } => Some(t_fail_s),
            Status::Ok => None,
        }),
    },
];

/// The result column called `name`.
pub fn result_column(name: &str) -> Option<&'static ResultColumn> {
    COLUMNS.iter().find(|c| c.name == name)
}

/// Whether `name` is a result column.
pub fn is_result(name: &str) -> bool {
    result_column(name).is_some()
}

/// How a job ended, as the table's `status` column says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RowStatus {
    Ok,
    Diverged,
    /// The job could not run: its model was invalid, or it panicked.
    Error,
}

impl RowStatus {
    /// docs/schema.md's word.
    pub fn as_str(self) -> &'static str {
        match self {
            RowStatus::Ok => "ok",
            RowStatus::Diverged => "diverged",
            RowStatus::Error => "error",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        [RowStatus::Ok, RowStatus::Diverged, RowStatus::Error]
            .into_iter()
            .find(|v| v.as_str() == s)
    }
}

/// The columns of a results table that identify a job rather than describe a design or a
/// result; every other column is a swept parameter or one of [`COLUMNS`].
pub const IDENTITY: [&str; 10] = [
    "job_key",
    "design_id",
    "replicate",
    "seed",
    "status",
    "error",
    "elapsed_s",
    "plan_index",
    "sample_index",
    "iteration",
];

/// A job's row.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRow {
    /// Position in the plan the row was made for (rewritten when a later plan reuses it).
    pub plan_index: u64,
    pub job_key: String,
    pub design_id: String,
    pub replicate: u32,
    pub seed: u64,
    pub status: RowStatus,
    pub error: Option<String>,
    pub elapsed_s: f64,
    /// Values of the swept parameters, in the plan's column order.
    pub params: Vec<f64>,
    /// Values of [`COLUMNS`], `None` where there is no result.
    pub metrics: Vec<Option<f64>>,
    /// Sampled designs: the row's position in the design matrix.
    pub sample_index: Option<u64>,
    /// Searched designs: the search iteration that evaluated it.
    pub iteration: Option<u32>,
}

impl JobRow {
    /// The row of a finished job (ok or diverged).
    pub fn from_result(spec: &super::JobSpec, r: &JobResult) -> Self {
        let metrics = COLUMNS.iter().map(|c| c.value(r)).collect();
        let status = match r.status {
            Status::Ok => RowStatus::Ok,
            // docs/schema.md: `error` is null unless the status is `error`.
            Status::Diverged { .. } => RowStatus::Diverged,
        };
        Self::new(spec, status, None, r.elapsed_s, metrics)
    }

    /// The row of a job that could not run: its model was invalid, or it panicked.
    pub fn from_error(spec: &super::JobSpec, message: String, elapsed_s: f64) -> Self {
        Self::new(
            spec,
            RowStatus::Error,
            Some(message),
            elapsed_s,
            vec![None; COLUMNS.len()],
        )
    }

    fn new(
        spec: &super::JobSpec,
        status: RowStatus,
        error: Option<String>,
        elapsed_s: f64,
        metrics: Vec<Option<f64>>,
    ) -> Self {
        Self {
            plan_index: spec.index,
            job_key: spec.job_key.clone(),
            design_id: spec.design_id.clone(),
            replicate: spec.replicate,
            seed: spec.seed,
            status,
            error,
            elapsed_s,
            params: spec.params.iter().map(|(_, v)| *v).collect(),
            metrics,
            sample_index: spec.sample_index,
            iteration: spec.iteration,
        }
    }

    pub fn failed(&self) -> bool {
        self.status != RowStatus::Ok
    }
}
