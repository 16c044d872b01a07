//! Validation: a [`ModelFile`] becomes a [`Model`] only when every number in it makes sense.
//! Each problem is reported against its dotted key, all of them at once.

use super::file::{Coefficients, FrameKind, ModelFile, MountOverride, PerMount, Speed};
use crate::physics::engine::{DriveTorque, InertialForce};
use crate::physics::excitation::FrameMotion;
use crate::physics::mounts::{KelvinLaw, Mount};

/// A checked model: everything a job needs, in SI units, with per-mount, per-axis
/// coefficients resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Powertrain mass M (kg).
    pub mass_kg: f64,
    /// Inertia tensor about the centre of gravity (kg m²), products entered with a minus sign.
    pub inertia_kg_m2: [[f64; 3]; 3],
    pub mounts: [Mount; 4],
    /// The engine's inertial force, when enabled.
    pub engine: Option<InertialForce>,
    /// The drive-torque reaction, when enabled.
    pub torque: Option<DriveTorque>,
    pub frame: FrameMotion,
    /// Integration step Δt (s).
    pub dt_s: f64,
    /// Number of steps N.
    pub steps: u64,
    /// Deformation beyond which a job has diverged (m).
    pub divergence_limit_m: f64,
    /// Welch segment length when spectral analysis is on.
    pub nperseg: Option<usize>,
    pub thermal: Option<Thermal>,
    /// Things the user should know about this model that do not stop it running.
    pub warnings: Vec<String>,
}

/// Convection of each mount (MODEL.md §5).
#[derive(Debug, Clone, PartialEq)]
pub struct Thermal {
    /// Heat-transfer coefficient αᵢ (W/(m² K)).
    pub alpha_w_m2k: [f64; 4],
    /// Convection area Sᵢ (m²).
    pub area_m2: [f64; 4],
    /// Heat capacity Cᵢ (J/K), for the transient C·dT/dt = Pᵢ − αS(T − T_amb).
    pub heat_capacity_j_k: Option<[f64; 4]>,
    /// Ambient and starting temperature (default: 20 °C).
    pub ambient_c: f64,
}

/// Collects problems as (key, message) while the model is built.
#[derive(Default)]
struct Checker {
    problems: Vec<(String, String)>,
}

impl Checker {
    fn fail(&mut self, key: &str, message: impl Into<String>) {
        let problem = (key.to_string(), message.into());
        // The same bad value inherited by many mount axes is one problem.
        if !self.problems.contains(&problem) {
            self.problems.push(problem);
        }
    }

    /// A finite number satisfying `ok`, described by `expected` ("a number > 0").
    fn number(&mut self, key: &str, x: f64, ok: impl Fn(f64) -> bool, expected: &str) -> f64 {
        if !x.is_finite() || !ok(x) {
            self.fail(key, format!("expected {expected}, got {x}"));
        }
        x
    }

    fn positive(&mut self, key: &str, x: f64) -> f64 {
        self.number(key, x, |x| x > 0.0, "a finite number > 0")
    }

    fn non_negative(&mut self, key: &str, x: f64) -> f64 {
        self.number(key, x, |x| x >= 0.0, "a finite number ≥ 0")
    }

    fn finite(&mut self, key: &str, x: f64) -> f64 {
        self.number(key, x, |_| true, "a finite number")
    }

    /// A vector of exactly `N` numbers, each checked by `each`.
    fn vector<const N: usize>(
        &mut self,
        key: &str,
        v: &[f64],
        each: impl Fn(f64) -> bool,
        expected: &str,
    ) -> [f64; N] {
        let mut out = [0.0; N];
        if v.len() != N {
            self.fail(key, format!("expected {N} numbers, got {}", v.len()));
            return out;
        }
        for (i, &x) in v.iter().enumerate() {
            if !x.is_finite() || !each(x) {
                self.fail(key, format!("item {}: expected {expected}, got {x}", i + 1));
            }
            out[i] = x;
        }
        out
    }
}

impl ModelFile {
    /// Validates every number and resolves the overrides: the only way to a [`Model`].
    pub fn check(&self) -> Result<Model, Vec<(String, String)>> {
        let mut c = Checker::default();
        let mut warnings = Vec::new();

        let mass_kg = c.positive("body.mass", self.body.mass);
        let principal: [f64; 3] = c.vector(
            "body.inertia",
            &self.body.inertia,
            |x| x > 0.0,
            "a number > 0",
        );
        let [ixy, ixz, iyz]: [f64; 3] = c.vector(
            "body.products",
            &self.body.products,
            |_| true,
            "a finite number",
        );
        let inertia_kg_m2 = [
            [principal[0], -ixy, -ixz],
            [-ixy, principal[1], -iyz],
            [-ixz, -iyz, principal[2]],
        ];
        if c.problems.is_empty() && !positive_definite(&inertia_kg_m2) {
            c.fail(
                "body.products",
                "the inertia tensor with these products is not positive definite",
            );
        }

        let mounts = self.check_mounts(&mut c);

        let e = &self.engine;
        let engine = {
            let (from, to) = match &e.speed_rpm {
                Speed::Constant(n) => {
                    let n = c.non_negative("engine.speed_rpm", *n);
                    (n, n)
                }
                Speed::Ramp(v) => {
                    let [a, b] = c.vector("engine.speed_rpm", v, |x| x >= 0.0, "a speed ≥ 0 rpm");
                    (a, b)
                }
            };
            let mass = c.non_negative("engine.reciprocating_mass", e.reciprocating_mass);
            let radius = c.non_negative("engine.crank_radius", e.crank_radius);
            let ratio = c.non_negative("engine.rod_ratio", e.rod_ratio);
            let point = c.vector("engine.force_point", &e.force_point, |_| true, "a number");
            let angle = c.finite("engine.mounting_angle_deg", e.mounting_angle_deg);
            let duration_s = self.solver.dt * self.solver.steps as f64;
            e.enabled.then(|| {
                let f = InertialForce::new(from, mass, radius, ratio, point, angle.to_radians());
                if to == from {
                    f
                } else {
                    f.ramp_to(to, duration_s)
                }
            })
        };

        let t = &self.torque;
        let torque = {
            let me = c.non_negative("torque.engine_torque", t.engine_torque);
            let i0 = c.non_negative("torque.final_drive", t.final_drive);
            let im = c.non_negative("torque.gear_ratio", t.gear_ratio);
            let modulation = c.number(
                "torque.modulation",
                t.modulation,
                |m| (0.0..=2.0).contains(&m),
                "a number from 0 to 2",
            );
            t.enabled.then_some(DriveTorque {
                mean_nm: me * i0 * im,
                modulation,
            })
        };

        let dt_s = c.positive("solver.dt", self.solver.dt);
        let steps = self.solver.steps;
        if steps == 0 {
            c.fail("solver.steps", "expected a whole number ≥ 1, got 0");
        }
        let divergence_limit_m =
            c.positive("solver.divergence_limit", self.solver.divergence_limit);

        let frame = self.check_frame(&mut c, dt_s, &mut warnings);

        let nperseg = if self.spectral.enabled {
            let n = self.spectral.nperseg;
            if n < 16 {
                c.fail(
                    "spectral.nperseg",
                    format!("expected at least 16 samples per segment, got {n}"),
                );
            } else if n > steps {
                c.fail(
                    "spectral.nperseg",
                    format!(
                        "a segment of {n} samples is longer than the record of {steps} steps \
                         (solver.steps); lower spectral.nperseg, raise solver.steps or set \
                         spectral.enabled = false"
                    ),
                );
            }
            Some(n as usize)
        } else {
            None
        };

        let thermal = self.thermal.as_ref().map(|th| Thermal {
            alpha_w_m2k: per_mount(&mut c, "thermal.alpha", &th.alpha),
            area_m2: per_mount(&mut c, "thermal.area", &th.area),
            heat_capacity_j_k: th
                .heat_capacity
                .as_ref()
                .map(|hc| per_mount(&mut c, "thermal.heat_capacity", hc)),
            ambient_c: c.finite("thermal.ambient_c", th.ambient_c.unwrap_or(20.0)),
        });

        if !c.problems.is_empty() {
            return Err(c.problems);
        }
        Ok(Model {
            mass_kg,
            inertia_kg_m2,
            mounts,
            engine,
            torque,
            frame,
            dt_s,
            steps,
            divergence_limit_m,
            nperseg,
            thermal,
            warnings,
        })
    }

    fn check_mounts(&self, c: &mut Checker) -> [Mount; 4] {
        let m = &self.mounts;
        let law_default = KelvinLaw {
            c1: 0.0,
            c2: 0.0,
            c3: 0.0,
            k1: 0.0,
            k2: 0.0,
        };
        let mut mounts = [Mount {
            position_m: [0.0; 3],
            axes: [law_default; 3],
        }; 4];
        if m.positions.len() != 4 {
            c.fail(
                "mounts.positions",
                format!("expected 4 mount positions, got {}", m.positions.len()),
            );
        } else {
            for (i, p) in m.positions.iter().enumerate() {
                let key = "mounts.positions";
                if p.len() != 3 {
                    c.fail(
                        key,
                        format!(
                            "mount {}: expected [a, b, c] (3 numbers), got {}",
                            i + 1,
                            p.len()
                        ),
                    );
                    continue;
                }
                for (k, &x) in p.iter().enumerate() {
                    if !x.is_finite() {
                        c.fail(
                            key,
                            format!("mount {}: expected a finite number, got {x}", i + 1),
                        );
                    }
                    mounts[i].position_m[k] = x;
                }
            }
        }
        let per_axis = [&m.x, &m.y, &m.z];
        for (i, over) in m.per_mount().into_iter().enumerate() {
            for (j, axis) in ["x", "y", "z"].into_iter().enumerate() {
                // The most specific table that gives a coefficient wins.
                let pick = |name: &str, top: f64| -> (f64, String) {
                    let mount_axis = over.as_ref().and_then(|o: &MountOverride| {
                        [&o.x, &o.y, &o.z][j].as_ref().and_then(|c| field(c, name))
                    });
                    let mount_all = over.as_ref().and_then(|o| field_mount(o, name));
                    let axis_all = per_axis[j].as_ref().and_then(|c| field(c, name));
                    if let Some(v) = mount_axis {
                        (v, format!("mounts.{}.{axis}.{name}", i + 1))
                    } else if let Some(v) = mount_all {
                        (v, format!("mounts.{}.{name}", i + 1))
                    } else if let Some(v) = axis_all {
                        (v, format!("mounts.{axis}.{name}"))
                    } else {
                        (top, format!("mounts.{name}"))
                    }
                };
                let law = &mut mounts[i].axes[j];
                let (v, key) = pick("c1", m.c1);
                law.c1 = c.non_negative(&key, v);
                let (v, key) = pick("c2", m.c2);
                law.c2 = c.finite(&key, v);
                let (v, key) = pick("c3", m.c3);
                law.c3 = c.non_negative(&key, v);
                let (v, key) = pick("k1", m.k1);
                law.k1 = c.non_negative(&key, v);
                let (v, key) = pick("k2", m.k2);
                law.k2 = c.non_negative(&key, v);
            }
        }
        mounts
    }

    fn check_frame(&self, c: &mut Checker, dt_s: f64, warnings: &mut Vec<String>) -> FrameMotion {
        let f = &self.excitation.frame;
        let amplitude = c.non_negative("excitation.frame.amplitude", f.amplitude);
        let amplitudes = match &f.amplitudes {
            Some(v) => c.vector(
                "excitation.frame.amplitudes",
                v,
                |x| x >= 0.0,
                "a number ≥ 0",
            ),
            None => [amplitude; 6],
        };
        let mut ignored = |key: &str, given: bool| {
            if given {
                warnings.push(format!(
                    "excitation.frame.{key} is ignored by kind `{}`",
                    kind_name(f.kind)
                ));
            }
        };
        match f.kind {
            FrameKind::Uniform => {
                ignored("frequencies_hz", f.frequencies_hz.is_some());
                ignored("phases_rad", f.phases_rad.is_some());
                let interval = f.sample_interval.unwrap_or(dt_s);
                let key = "excitation.frame.sample_interval";
                let mut steps_per_sample = 1;
                if !(interval.is_finite() && interval > 0.0) {
                    c.fail(key, format!("expected a finite number > 0, got {interval}"));
                } else if dt_s > 0.0 {
                    let ratio = (interval / dt_s).round();
                    if ratio < 1.0 || (ratio * dt_s - interval).abs() > 1e-9 * interval {
                        let below = (interval / dt_s).floor().max(1.0) * dt_s;
                        c.fail(
                            key,
                            format!(
                                "expected a whole multiple of solver.dt = {dt_s} s, got \
                                 {interval} s (e.g. {below:e} or {:e})",
                                below + dt_s
                            ),
                        );
                    } else {
                        steps_per_sample = ratio as u64;
                    }
                }
                if interval < 1e-3 && amplitudes.iter().any(|&a| a > 0.0) {
                    warnings.push(format!(
                        "kind `uniform` draws a new frame sample every {interval:e} s: its heat \
                         grows like 1/Δtₑ² (frame velocity ≈ amplitude/Δtₑ), which is why the \
                         paper's heat flux reaches megawatts; below 1 ms the heat says more \
                         about Δtₑ than about the mounts"
                    ));
                }
                FrameMotion::Uniform {
                    amplitudes,
                    steps_per_sample,
                }
            }
            FrameKind::Sine => {
                ignored("sample_interval", f.sample_interval.is_some());
                let key = "excitation.frame.frequencies_hz";
                let frequencies_hz = match &f.frequencies_hz {
                    Some(v) => c.vector(key, v, |x| x >= 0.0, "a frequency ≥ 0 Hz"),
                    None => {
                        c.fail(key, "kind `sine` needs 6 frequencies (Hz), one per channel");
                        [0.0; 6]
                    }
                };
                let phases_rad = match &f.phases_rad {
                    Some(v) => c.vector("excitation.frame.phases_rad", v, |_| true, "a number"),
                    None => [0.0; 6],
                };
                FrameMotion::Sine {
                    amplitudes,
                    frequencies_hz,
                    phases_rad,
                }
            }
            FrameKind::None => {
                ignored("sample_interval", f.sample_interval.is_some());
                ignored("frequencies_hz", f.frequencies_hz.is_some());
                ignored("phases_rad", f.phases_rad.is_some());
                FrameMotion::None
            }
        }
    }
}

fn kind_name(kind: FrameKind) -> &'static str {
    match kind {
        FrameKind::Uniform => "uniform",
        FrameKind::Sine => "sine",
        FrameKind::None => "none",
    }
}

fn field(c: &Coefficients, name: &str) -> Option<f64> {
    match name {
        "c1" => c.c1,
        "c2" => c.c2,
        "c3" => c.c3,
        "k1" => c.k1,
        "k2" => c.k2,
        _ => unreachable!("coefficient names are c1 c2 c3 k1 k2"),
    }
}

fn field_mount(o: &MountOverride, name: &str) -> Option<f64> {
    match name {
        "c1" => o.c1,
        "c2" => o.c2,
        "c3" => o.c3,
        "k1" => o.k1,
        "k2" => o.k2,
        _ => unreachable!("coefficient names are c1 c2 c3 k1 k2"),
    }
}

fn per_mount(c: &mut Checker, key: &str, v: &PerMount) -> [f64; 4] {
    match v {
        PerMount::All(x) => [c.positive(key, *x); 4],
        PerMount::Each(v) => c.vector(key, v, |x| x > 0.0, "a number > 0"),
    }
}

/// Sylvester's criterion for a symmetric 3×3 matrix.
fn positive_definite(m: &[[f64; 3]; 3]) -> bool {
    let d1 = m[0][0];
    let d2 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let d3 = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    d1 > 0.0 && d2 > 0.0 && d3 > 0.0
}
