//! The model file: the serde tree of the keys docs/schema.md lists (its "Model-file keys"), as
//! a user writes it.
//!
//! Every struct defaults to the `paper-classic` preset, so a model file (or a `[set]` table)
//! states only what differs from it. Nothing here is checked beyond its TOML type: the only way
//! to a model that can run is [`ModelFile::check`](super::check), which validates every number.

use serde::{Deserialize, Deserializer, Serialize};

/// The whole description of one job (a preset is a built-in one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ModelFile {
    pub body: BodyFile,
    pub mounts: MountsFile,
    pub engine: EngineFile,
    pub torque: TorqueFile,
    pub excitation: ExcitationFile,
    pub solver: SolverFile,
    pub spectral: SpectralFile,
    /// Convection of each mount (docs/physics.md §5); absent: no temperature is reported.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thermal: Option<ThermalFile>,
    /// The static position (docs/physics.md §13); absent: no gravity, no held torque.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub statics: Option<StaticsFile>,
}

/// `[statics]`: what the static position carries (docs/physics.md §13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct StaticsFile {
    /// Whether the powertrain's weight M g rests on the mounts (default: false; the paper's
    /// model is written about its static position).
    pub gravity: bool,
    /// Whether the static position also holds the mean drive torque about the crank axis
    /// (default: `none`).
    pub torque: StaticTorque,
}

/// `statics.torque`: the torque the static position holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StaticTorque {
    /// None: the drive torque winds the powertrain up in the run (default).
    #[default]
    None,
    /// The mean drive torque Mₑ i₀ i_m about `engine.crank_axis`.
    Mean,
}

/// The powertrain as a rigid body (docs/physics.md §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyFile {
    /// Mass M (default: 1680 kg).
    pub mass: f64,
    /// Principal moments Iₓ, I_y, I_z (default: [85, 35, 72] kg m²).
    pub inertia: Vec<f64>,
    /// Products of inertia [I_xy, I_xz, I_yz] = [∫xy dm, ∫xz dm, ∫yz dm] (default: 0 kg m²);
    /// they enter the inertia tensor with a minus sign.
    pub products: Vec<f64>,
}

impl Default for BodyFile {
    fn default() -> Self {
        Self {
            mass: 1680.0,
            inertia: vec![85.0, 35.0, 72.0],
            products: vec![0.0, 0.0, 0.0],
        }
    }
}

/// The four mounts: positions and Kelvin coefficients (docs/physics.md §2).
///
/// A coefficient is looked up from the most specific table that gives it: `mounts.1.z`,
/// then `mounts.1`, then `mounts.z`, then `mounts`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountsFile {
    /// Mount points rᵢ = (aᵢ, bᵢ, cᵢ) from the centre of gravity, mounts 1–4 (m).
    pub positions: Vec<Vec<f64>>,
    /// Linear stiffness c₁ (default: 1.2e6 N/m).
    pub c1: f64,
    /// Quadratic stiffness c₂ (default: 2.5e5 N/m²).
    pub c2: f64,
    /// Cubic stiffness c₃ (default: 6.0e4 N/m³).
    pub c3: f64,
    /// Linear damping k₁ (default: 620 N s/m, `paper-classic`).
    pub k1: f64,
    /// Quadratic damping k₂ (default: 1 N s²/m², `paper-classic`).
    pub k2: f64,
    /// Orientation [α, β, γ] of every mount's axes u, v, w: R = R_z(γ) R_y(β) R_x(α)
    /// (default: [0, 0, 0] °, the body axes; docs/physics.md §2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angles_deg: Option<Vec<f64>>,
    /// α of every mount alone (°), over `angles_deg`: a key a sweep axis can move.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_deg: Option<f64>,
    /// β of every mount alone (°), over `angles_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta_deg: Option<f64>,
    /// γ of every mount alone (°), over `angles_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma_deg: Option<f64>,
    /// Every mount's kind (default: `kelvin`; docs/physics.md §11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<KindName>,
    /// Every hydraulic mount's fluid (docs/physics.md §11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hydraulic: Option<HydraulicFile>,
    /// Maxwell branches along the axis [[kⱼ (N/m), τⱼ (s)], …], at most 8 (docs/physics.md
    /// §11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub branches: Option<Vec<Vec<f64>>>,
    /// Maxwell: a loss factor η = Im K*/Re K* to fit branches to, one a decade.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
    /// Maxwell: the band [f_lo, f_hi] of `loss_factor` (default: [2, 100] Hz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<Vec<f64>>,
    /// Stop: the gap g from the static position beyond which the stop acts (m; default: 0, no
    /// stop; docs/physics.md §13).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap_m: Option<f64>,
    /// Stop: its stiffness k_s beyond the gap (N/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_c1: Option<f64>,
    /// Stop: its damping c_s while in contact (default: 0 N s/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_k1: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<Coefficients>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<Coefficients>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z: Option<Coefficients>,
    #[serde(rename = "1", skip_serializing_if = "Option::is_none")]
    pub m1: Option<MountOverride>,
    #[serde(rename = "2", skip_serializing_if = "Option::is_none")]
    pub m2: Option<MountOverride>,
    #[serde(rename = "3", skip_serializing_if = "Option::is_none")]
    pub m3: Option<MountOverride>,
    #[serde(rename = "4", skip_serializing_if = "Option::is_none")]
    pub m4: Option<MountOverride>,
}

impl Default for MountsFile {
    fn default() -> Self {
        Self {
            positions: vec![
                vec![0.5, 0.4, 0.1],
                vec![0.5, -0.4, 0.1],
                vec![-0.5, 0.4, 0.1],
                vec![-0.5, -0.4, 0.1],
            ],
            c1: 1.2e6,
            c2: 2.5e5,
            c3: 6.0e4,
            k1: 620.0,
            k2: 1.0,
            angles_deg: None,
            alpha_deg: None,
            beta_deg: None,
            gamma_deg: None,
            kind: None,
            hydraulic: None,
            branches: None,
            loss_factor: None,
            band_hz: None,
            gap_m: None,
            stop_c1: None,
            stop_k1: None,
            x: None,
            y: None,
            z: None,
            m1: None,
            m2: None,
            m3: None,
            m4: None,
        }
    }
}

impl MountsFile {
    /// The per-mount override tables, mounts 1–4.
    pub fn per_mount(&self) -> [&Option<MountOverride>; 4] {
        [&self.m1, &self.m2, &self.m3, &self.m4]
    }
}

/// Kelvin coefficients that override a wider table; absent ones are inherited.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Coefficients {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c1: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c3: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k2: Option<f64>,
    /// Maxwell branches along the axis [[kⱼ (N/m), τⱼ (s)], …], at most 8 (docs/physics.md
    /// §11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub branches: Option<Vec<Vec<f64>>>,
    /// Maxwell: a loss factor η = Im K*/Re K* to fit branches to, one a decade.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
    /// Maxwell: the band [f_lo, f_hi] of `loss_factor` (default: [2, 100] Hz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<Vec<f64>>,
    /// Stop: the gap g from the static position beyond which the stop acts (m; default: 0, no
    /// stop; docs/physics.md §13).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap_m: Option<f64>,
    /// Stop: its stiffness k_s beyond the gap (N/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_c1: Option<f64>,
    /// Stop: its damping c_s while in contact (default: 0 N s/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_k1: Option<f64>,
}

/// A table's Maxwell keys (`branches`, `loss_factor`, `band_hz`), borrowed: the most specific
/// table that gives `branches` or `loss_factor` wins (docs/physics.md §11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prony<'a> {
    pub branches: Option<&'a Vec<Vec<f64>>>,
    pub loss_factor: Option<f64>,
    pub band_hz: Option<&'a Vec<f64>>,
}

macro_rules! prony_of {
    ($($t:ty),*) => {$(
        impl $t {
            /// This table's Maxwell keys.
            pub fn prony(&self) -> Prony<'_> {
                Prony {
                    branches: self.branches.as_ref(),
                    loss_factor: self.loss_factor,
                    band_hz: self.band_hz.as_ref(),
                }
            }
        }
    )*};
}

prony_of!(MountsFile, MountOverride, Coefficients);

/// A mount's kind, as the model file names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KindName {
    Kelvin,
    Maxwell,
    Hydraulic,
}

/// `mounts.hydraulic`, `mounts.<n>.hydraulic`: a hydraulic mount's fluid, along its w axis
/// (docs/physics.md §11); a mount's own key wins over everyone's, a key given by neither has
/// the default written beside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct HydraulicFile {
    /// Effective piston area A_p (default: 5e-3 m²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub piston_area_m2: Option<f64>,
    /// Upper chamber's compliance C₁ (default: A_p²/c₁ of the w axis, so that K(∞) = 2c₁;
    /// m⁵/N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upper_compliance_m5_n: Option<f64>,
    /// Lower chamber's compliance C₂ (default: 2e-9 m⁵/N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lower_compliance_m5_n: Option<f64>,
    /// Inertia of the fluid in the track I_t (default: 7.96e6 kg/m⁴).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub track_inertia_kg_m4: Option<f64>,
    /// Track resistance R_t, > 0 (default: 4.2e8 N s/m⁵).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub track_resistance_n_s_m5: Option<f64>,
    /// Quadratic track resistance R_q (default: 0 N s²/m⁸).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub track_resistance_quadratic_n_s2_m8: Option<f64>,
    /// Decoupler gap g_d from the plate's middle to a stop; 0: no decoupler (default: 0 m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decoupler_gap_m: Option<f64>,
    /// Decoupler plate area A_d (default: 1e-3 m²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decoupler_area_m2: Option<f64>,
    /// Inertia of the plate and the fluid it moves I_d (default: 1e4 kg/m⁴).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decoupler_inertia_kg_m4: Option<f64>,
    /// Decoupler resistance R_d (default: 8.8e6 N s/m⁵).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decoupler_resistance_n_s_m5: Option<f64>,
    /// Stiffness of the decoupler's stops k_s (default: 100/C₁ N/m⁵).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decoupler_stop_stiffness_n_m5: Option<f64>,
}

/// One mount's overrides: for all its axes, or for one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MountOverride {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c1: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c3: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k2: Option<f64>,
    /// This mount's orientation [α, β, γ] (°), over `mounts.angles_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angles_deg: Option<Vec<f64>>,
    /// This mount's α alone (°), over its `angles_deg`: a key a sweep axis can move.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_deg: Option<f64>,
    /// This mount's β alone (°), over its `angles_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta_deg: Option<f64>,
    /// This mount's γ alone (°), over its `angles_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma_deg: Option<f64>,
    /// This mount's kind, over `mounts.kind`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<KindName>,
    /// This mount's fluid, key by key over `mounts.hydraulic`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hydraulic: Option<HydraulicFile>,
    /// Maxwell branches along the axis [[kⱼ (N/m), τⱼ (s)], …], at most 8 (docs/physics.md
    /// §11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub branches: Option<Vec<Vec<f64>>>,
    /// Maxwell: a loss factor η = Im K*/Re K* to fit branches to, one a decade.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
    /// Maxwell: the band [f_lo, f_hi] of `loss_factor` (default: [2, 100] Hz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<Vec<f64>>,
    /// Stop: the gap g from the static position beyond which the stop acts (m; default: 0, no
    /// stop; docs/physics.md §13).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap_m: Option<f64>,
    /// Stop: its stiffness k_s beyond the gap (N/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_c1: Option<f64>,
    /// Stop: its damping c_s while in contact (default: 0 N s/m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_k1: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<Coefficients>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<Coefficients>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z: Option<Coefficients>,
}

/// The engine's second-order inertial force (docs/physics.md §3, paper eqs 28–29).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngineFile {
    /// Whether the inertial force acts (default: true).
    pub enabled: bool,
    /// Engine speed n (default: 1300 rpm, the speed of maximum torque), or a run-up
    /// `[from, to]` changing linearly over the run.
    pub speed_rpm: Speed,
    /// Reduced reciprocating mass m_r per cylinder (default: 2.6 kg).
    pub reciprocating_mass: f64,
    /// Crank radius r (default: 0.065 m).
    pub crank_radius: f64,
    /// Connecting-rod ratio λ = r/l (default: 0.283).
    pub rod_ratio: f64,
    /// Point E where the force acts, from the centre of gravity (default: [0.3, 0, 0.1] m).
    pub force_point: Vec<f64>,
    /// Cylinder axis angle γ from vertical, about y (default: 0°).
    pub mounting_angle_deg: f64,
    /// Direction of the crankshaft in body axes, for the torque-roll axis (default: [1, 0, 0],
    /// x; any length, normalised).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crank_axis: Option<Vec<f64>>,
    /// Number of cylinders N of the inline engine, 4 or 6 (default: 4, the paper's): it sets
    /// the firing order and the free inertial force (4: the second-order force; 6: none,
    /// docs/physics.md §12).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cylinders: Option<u32>,
    /// Strokes of the working cycle, 4 or 2 (default: 4): the engine fires at order 2N/strokes
    /// of the crank, N·n/120 Hz for a four-stroke.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strokes: Option<u32>,
}

impl Default for EngineFile {
    fn default() -> Self {
        Self {
            enabled: true,
            speed_rpm: Speed::Constant(1300.0),
            reciprocating_mass: 2.6,
            crank_radius: 0.065,
            rod_ratio: 0.283,
            force_point: vec![0.3, 0.0, 0.1],
            mounting_angle_deg: 0.0,
            crank_axis: None,
            cylinders: None,
            strokes: None,
        }
    }
}

/// A constant engine speed or a linear run-up over the run (rpm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Speed {
    Constant(f64),
    Ramp(Vec<f64>),
}

/// The drive-torque reaction on the roll coordinate (docs/physics.md §3, paper eq 30).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TorqueFile {
    /// Whether the torque acts (default: true).
    pub enabled: bool,
    /// Engine torque Mₑ (default: 428 N m).
    pub engine_torque: f64,
    /// Final drive ratio i₀ (default: 3.83).
    pub final_drive: f64,
    /// Gear ratio i_m (default: 1, direct gear).
    pub gear_ratio: f64,
    /// Random modulation: the factor is 1 − modulation/2 + modulation·U (default: 0.1).
    pub modulation: f64,
    /// Peak amplitude of the torque pulsation at the firing order about the crank axis (on the
    /// roll coordinate, like the drive torque), T cos(k φ + φ_k) (default: 0 N m, none;
    /// docs/physics.md §12).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub firing_amplitude_nm: Option<f64>,
    /// Phase φ_k of the firing pulsation against the crank's phase (default: 0 rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub firing_phase_rad: Option<f64>,
    /// Torque harmonics of any orders, rows [order, amplitude N m] or [order, amplitude N m,
    /// phase rad] (default: none), beside the firing one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub harmonics: Option<Vec<Vec<f64>>>,
}

impl Default for TorqueFile {
    fn default() -> Self {
        Self {
            enabled: true,
            engine_torque: 428.0,
            final_drive: 3.83,
            gear_ratio: 1.0,
            modulation: 0.1,
            firing_amplitude_nm: None,
            firing_phase_rad: None,
            harmonics: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ExcitationFile {
    pub frame: FrameFile,
}

/// How the chassis frame moves (docs/physics.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameKind {
    /// A new uniform random sample per channel every `sample_interval`, linearly interpolated.
    Uniform,
    /// A sine per channel with exact velocity.
    Sine,
    /// The frame is still.
    None,
    /// Per-channel acceleration PSD tables, synthesised with seeded phases.
    Psd,
    /// An ISO 8608 road through the truck's quarter-vehicles.
    Road,
    /// The same road, with the truck's frame, suspensions and wheels integrated with the
    /// powertrain.
    Vehicle,
    /// A measured signal from CSV or Parquet.
    File,
}

/// The frame-motion table `[excitation.frame]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameFile {
    /// Kind of motion (default: `uniform`).
    pub kind: FrameKind,
    /// Amplitude of all six channels (default: 0.01; m or rad; uniform: peak-to-peak).
    pub amplitude: f64,
    /// Per-channel amplitudes x0 y0 z0 roll0 pitch0 yaw0; wins over `amplitude`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitudes: Option<Vec<f64>>,
    /// Uniform: interval between samples Δtₑ, a whole multiple of `solver.dt`
    /// (default: `solver.dt`, s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_interval: Option<f64>,
    /// Sine: frequency per channel (Hz); required for `sine`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequencies_hz: Option<Vec<f64>>,
    /// Sine: phase per channel (default: 0 rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phases_rad: Option<Vec<f64>>,
    /// Psd: the acceleration PSD tables.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psd: Option<PsdFile>,
    /// Road: the road and the truck.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub road: Option<RoadFile>,
    /// File: the measured signal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<SignalFile>,
}

/// `[excitation.frame.file]`: measured frame motion, CSV (a header row of names) or Parquet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SignalFile {
    /// The file; a relative path is relative to the model or sweep file that names it, or to
    /// the current folder for `--set` (required).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    /// The time column, evenly spaced and increasing (default: "t_s", s).
    pub time_column: String,
    /// What the channel columns hold: "displacement" (m, rad) or "acceleration" (m/s², rad/s²)
    /// (default: "displacement").
    pub quantity: String,
    /// Acceleration: the high-pass corner of the double integration (default: 0.5 Hz).
    pub highpass_hz: f64,
}

impl Default for SignalFile {
    fn default() -> Self {
        Self {
            path: None,
            time_column: "t_s".into(),
            quantity: "displacement".into(),
            highpass_hz: 0.5,
        }
    }
}

/// `[excitation.frame.psd]`: one-sided acceleration PSD tables [[f_hz, G], …] per channel,
/// G in (m/s²)²/Hz for x0 y0 z0 and (rad/s²)²/Hz for roll0 pitch0 yaw0; a channel left out is
/// still.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PsdFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y0: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z0: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roll0: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch0: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yaw0: Option<Vec<Vec<f64>>>,
    /// The band synthesised [f_lo, f_hi] (default: the tables' span, Hz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<Vec<f64>>,
}

/// `[excitation.frame.road]`: an ISO 8608 road and a 12 t two-axle truck (defaults below).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoadFile {
    /// ISO 8608 class "A" … "H" (default: "C" unless `gd_n0` is given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub class: Option<String>,
    /// G_d(n₀) directly, instead of a class (m³).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gd_n0: Option<f64>,
    /// Vehicle speed (default: 60 km/h).
    pub speed_kmh: f64,
    /// Wheelbase (default: 4.5 m).
    pub wheelbase_m: f64,
    /// Track width (default: 2.0 m).
    pub track_m: f64,
    /// Powertrain centre of gravity behind the front axle (default: 1.2 m).
    pub powertrain_position_m: f64,
    /// Sprung mass per corner (default: 2500 kg).
    pub sprung_mass_kg: f64,
    /// Unsprung mass per corner (default: 450 kg).
    pub unsprung_mass_kg: f64,
    /// Tyre stiffness per corner (default: 1.8e6 N/m).
    pub tyre_stiffness: f64,
    /// Suspension stiffness per corner (default: 3.0e5 N/m).
    pub suspension_stiffness: f64,
    /// Suspension damping per corner (default: 1.2e4 N s/m).
    pub suspension_damping: f64,
    /// The band synthesised [f_lo, f_hi] (default: ISO 8608's 0.011–2.83 cycle/m at the
    /// speed, capped at 1/(8·sample_interval); Hz).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<Vec<f64>>,
    /// Vehicle: the frame's mass without the powertrain (default: 4·sprung_mass_kg − body.mass,
    /// kg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_mass_kg: Option<f64>,
    /// Vehicle: the frame's roll and pitch inertia about its centre of gravity (default: the
    /// corners' masses', less the powertrain's; kg m²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_inertia: Option<Vec<f64>>,
    /// Vehicle: the frame's centre of gravity behind the front axle (default: where the sprung
    /// mass's is midway between the axles; m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_position_m: Option<f64>,
}

impl Default for RoadFile {
    fn default() -> Self {
        Self {
            class: None,
            gd_n0: None,
            speed_kmh: 60.0,
            wheelbase_m: 4.5,
            track_m: 2.0,
            powertrain_position_m: 1.2,
            sprung_mass_kg: 2500.0,
            unsprung_mass_kg: 450.0,
            tyre_stiffness: 1.8e6,
            suspension_stiffness: 3.0e5,
            suspension_damping: 1.2e4,
            band_hz: None,
            frame_mass_kg: None,
            frame_inertia: None,
            frame_position_m: None,
        }
    }
}

impl Default for FrameFile {
    fn default() -> Self {
        Self {
            kind: FrameKind::Uniform,
            amplitude: 0.01,
            amplitudes: None,
            sample_interval: None,
            frequencies_hz: None,
            phases_rad: None,
            psd: None,
            road: None,
            file: None,
        }
    }
}

/// The fixed-step integrator (docs/physics.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverFile {
    /// Integration step Δt (default: 1e-4 s).
    pub dt: f64,
    /// Number of steps N (default: 524288).
    #[serde(deserialize_with = "whole_number")]
    pub steps: u64,
    /// Largest mount deformation before a job counts as diverged (default: 0.5 m).
    pub divergence_limit: f64,
}

impl Default for SolverFile {
    fn default() -> Self {
        Self {
            dt: 1e-4,
            steps: 524_288,
            divergence_limit: 0.5,
        }
    }
}

/// Spectral analysis of the run (docs/physics.md §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpectralFile {
    /// Whether the partial-coherence analysis runs (default: true).
    pub enabled: bool,
    /// Welch segment length (default: 4096 samples).
    #[serde(deserialize_with = "whole_number")]
    pub nperseg: u64,
    /// Highest frequency analysed (Hz); absent: the excitation kind's default (docs/physics.md §7).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<f64>,
}

impl Default for SpectralFile {
    fn default() -> Self {
        Self {
            enabled: true,
            nperseg: 4096,
            band_hz: None,
        }
    }
}

/// Convection of each mount (docs/physics.md §5, paper eq 41): one number for all four or four.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalFile {
    /// Heat-transfer coefficient α (W/(m² K)).
    pub alpha: PerMount,
    /// Convection area S (m²).
    pub area: PerMount,
    /// Heat capacity C (J/K): with it, each mount's temperature follows
    /// C·dT/dt = Pᵢ(t) − α·S·(T − T_amb) during the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heat_capacity: Option<PerMount>,
    /// Ambient temperature (°C; default: 20).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ambient_c: Option<f64>,
    /// Coefficients that follow each mount's temperature (docs/physics.md §9); needs
    /// `heat_capacity`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupling: Option<CouplingFile>,
}

/// `[thermal.coupling]`: how a mount's stiffness and damping follow its temperature.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingFile {
    /// β of c₁, c₂, c₃: c(T) = c_ref·(1 + β(T − T_ref)) (1/K; default 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness_per_k: Option<f64>,
    /// How the damping k₁, k₂ follows the temperature (default `linear`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_law: Option<DampingLawName>,
    /// β_k of the `linear` damping law (1/K; default 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_per_k: Option<f64>,
    /// C₁ of the WLF law (default 8.86).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wlf_c1: Option<f64>,
    /// C₂ of the WLF law (K; default 101.6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wlf_c2_k: Option<f64>,
    /// T_s of the WLF law (°C; default `reference_c`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wlf_reference_c: Option<f64>,
    /// E_a of the Arrhenius law (J/mol).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub activation_energy_j_per_mol: Option<f64>,
    /// T_ref, where the model's coefficients hold (°C; default `thermal.ambient_c`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_c: Option<f64>,
    /// φ_min, the smallest factor a coefficient keeps (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floor: Option<f64>,
}

impl CouplingFile {
    /// The keys given, in the table's order.
    pub fn given(&self) -> Vec<&'static str> {
        [
            ("stiffness_per_k", self.stiffness_per_k.is_some()),
            ("damping_law", self.damping_law.is_some()),
            ("damping_per_k", self.damping_per_k.is_some()),
            ("wlf_c1", self.wlf_c1.is_some()),
            ("wlf_c2_k", self.wlf_c2_k.is_some()),
            ("wlf_reference_c", self.wlf_reference_c.is_some()),
            (
                "activation_energy_j_per_mol",
                self.activation_energy_j_per_mol.is_some(),
            ),
            ("reference_c", self.reference_c.is_some()),
            ("floor", self.floor.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, given)| given.then_some(k))
        .collect()
    }
}

/// The damping laws of `[thermal.coupling] damping_law`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingLawName {
    Linear,
    Wlf,
    Arrhenius,
}

/// A per-mount parameter given once for all mounts or as four values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerMount {
    All(f64),
    Each(Vec<f64>),
}

/// Accepts an integer, or a float with no fractional part (sweep axes carry floats), from 1
/// to 2⁶³ − 1; every other value is named in one message with that range (0 passes here and
/// is refused by the model's check, with the same words).
fn whole_number<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    struct Whole;
    const LARGEST: u64 = i64::MAX as u64;
    fn wrong<E: serde::de::Error>(got: impl std::fmt::Display) -> E {
        E::custom(format!(
            "expected a whole number ≥ 1 (and at most {LARGEST}), got {got}"
        ))
    }
    impl serde::de::Visitor<'_> for Whole {
        type Value = u64;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "a whole number ≥ 1")
        }
        fn visit_i64<E: serde::de::Error>(self, i: i64) -> Result<u64, E> {
            u64::try_from(i).map_err(|_| wrong(i))
        }
        fn visit_u64<E: serde::de::Error>(self, u: u64) -> Result<u64, E> {
            if u <= LARGEST { Ok(u) } else { Err(wrong(u)) }
        }
        fn visit_f64<E: serde::de::Error>(self, f: f64) -> Result<u64, E> {
            if f >= 0.0 && f.fract() == 0.0 && f < 2f64.powi(63) {
                Ok(f as u64)
            } else if f.abs() >= 1e16 {
                // Not the 300 digits a value like 1e300 prints with `{}`.
                Err(wrong(format!("{f:e}")))
            } else {
                Err(wrong(f))
            }
        }
        fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<u64, E> {
            Err(wrong(format!("\"{}\"", crate::format::shortened(s))))
        }
        fn visit_bool<E: serde::de::Error>(self, b: bool) -> Result<u64, E> {
            Err(wrong(b))
        }
    }
    d.deserialize_any(Whole)
}
