//! The harmonic response of the linearised powertrain (docs/physics.md §12): the dynamic
//! stiffness Z(ω) = −ω²M + Σᵢ Jᵢᵀ Rᵢ diag(K*ᵢ(ω)) Rᵢᵀ Jᵢ, the displacement Δq̂ = Z⁻¹ F̂ for a
//! load F̂, and what follows from it mount by mount: the deformation along the mount's axes,
//! the force it passes to the frame, the power it dissipates.
//!
//! The frame stands still: the loads are the engine's. Amplitudes are complex and peak.

use super::Complex;
use super::solve::{Singular, solve6};
use super::stiffness::{self, AxisStiffness};
use crate::physics::eom::Powertrain;
use crate::physics::modal;
use crate::physics::mounts::{Mount, generalised_force};

/// The powertrain linearised about q = 0: its mass matrix and each mount's kinematics and
/// complex stiffness.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearised {
    /// M_mass (kg, kg m²).
    mass: [[f64; 6]; 6],
    mounts: Vec<LinearMount>,
}

/// One mount as the response needs it.
#[derive(Debug, Clone, PartialEq)]
struct LinearMount {
    /// The mount itself: its point and rotation.
    mount: Mount,
    /// Rᵀ J: row j the deformation along local axis j for a unit of each coordinate.
    local_jacobian: [[f64; 6]; 3],
    /// K*(ω) along the local axes u, v, w.
    axes: [AxisStiffness; 3],
}

/// The response to one harmonic load at one frequency (peak amplitudes).
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// Δq̂: the powertrain's translations (m) and rotations (rad).
    pub displacement: [Complex; 6],
    /// D̂ of each mount along its own axes u, v, w (m).
    pub deformation_m: [[Complex; 3]; 4],
    /// The force each mount puts on the frame, in vehicle axes x, y, z (N): Rᵢ K*ᵢ D̂ᵢ.
    pub force_n: [[Complex; 3]; 4],
    /// The sum of the mounts' forces on the frame as forces (N) and moments about C (N m):
    /// Σᵢ Jᵢᵀ Rᵢ K*ᵢ D̂ᵢ.
    pub frame_wrench: [Complex; 6],
    /// Mean dissipated power of each mount along its own axes, ½ ω Im K* |D̂|² (W).
    pub power_w: [[f64; 3]; 4],
}

impl Linearised {
    /// `powertrain` linearised about its rest position q = 0, its mounts of the kinds
    /// `axes` gives (each mount's K* along u, v, w), in the powertrain's order.
    pub fn with_axes(powertrain: &Powertrain, axes: &[[AxisStiffness; 3]]) -> Self {
        let mut linear = Self::of(powertrain);
        for (mount, axes) in linear.mounts.iter_mut().zip(axes) {
            mount.axes = axes.clone();
        }
        linear
    }

    /// `powertrain` linearised about its rest position q = 0, on Kelvin mounts.
    pub fn of(powertrain: &Powertrain) -> Self {
        let m = modal::mass_matrix(powertrain);
        Self {
            mass: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
            mounts: powertrain
                .mounts
                .iter()
                .map(|mount| LinearMount {
                    mount: *mount,
                    local_jacobian: mount.local_jacobian(),
                    axes: stiffness::of_mount(mount),
                })
                .collect(),
        }
    }

    /// Z(ω) (N/m, N, N m/rad) at `omega_rad_s` (rad/s).
    pub fn dynamic_stiffness(&self, omega_rad_s: f64) -> [[Complex; 6]; 6] {
        let w2 = omega_rad_s * omega_rad_s;
        let mut z: [[Complex; 6]; 6] = std::array::from_fn(|r| {
            std::array::from_fn(|c| Complex::new(-w2 * self.mass[r][c], 0.0))
        });
        for m in &self.mounts {
            for (row, law) in m.local_jacobian.iter().zip(&m.axes) {
                let k = law.at(omega_rad_s);
                for r in 0..6 {
                    if row[r] == 0.0 {
                        continue;
                    }
                    for c in 0..6 {
                        z[r][c] += k * (row[r] * row[c]);
                    }
                }
            }
        }
        z
    }

    /// The response to the generalised load `load` (N, N m; complex peak amplitudes) at
    /// `omega_rad_s` (rad/s).
    pub fn respond(&self, omega_rad_s: f64, load: &[Complex; 6]) -> Result<Response, Singular> {
        let dq = solve6(self.dynamic_stiffness(omega_rad_s), *load)?;
        let zero = Complex::new(0.0, 0.0);
        let mut out = Response {
            displacement: dq,
            deformation_m: [[zero; 3]; 4],
            force_n: [[zero; 3]; 4],
            frame_wrench: [zero; 6],
            power_w: [[0.0; 3]; 4],
        };
        for (i, m) in self.mounts.iter().enumerate() {
            let mut local_force = [zero; 3];
            for (j, row) in m.local_jacobian.iter().enumerate() {
                let d: Complex = (0..6).map(|k| dq[k] * row[k]).sum();
                let k = m.axes[j].at(omega_rad_s);
                out.deformation_m[i][j] = d;
                local_force[j] = k * d;
                out.power_w[i][j] = 0.5 * omega_rad_s * k.im * d.norm_sqr();
            }
            let force = to_vehicle(&m.mount, local_force);
            out.force_n[i] = force;
            let re = generalised_force(m.mount.position_m, force.map(|f| f.re));
            let im = generalised_force(m.mount.position_m, force.map(|f| f.im));
            for k in 0..6 {
                out.frame_wrench[k] += Complex::new(re[k], im[k]);
            }
        }
        Ok(out)
    }
}

/// R f̂ for a mount's complex local force `f` (vehicle axes; `f` itself without a rotation).
fn to_vehicle(mount: &Mount, f: [Complex; 3]) -> [Complex; 3] {
    match &mount.rotation {
        None => f,
        Some(r) => std::array::from_fn(|k| (0..3).map(|j| f[j] * r[k][j]).sum()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::mounts::{KelvinLaw, rotation};

    fn powertrain(k1: f64, angles: [f64; 3]) -> Powertrain {
        let law = KelvinLaw {
            c1: 1.2e6,
            c2: 0.0,
            c3: 0.0,
            k1,
            k2: 0.0,
        };
        let at = |p: [f64; 3]| Mount {
            position_m: p,
            axes: [law; 3],
            rotation: rotation(angles),
            stops: [None; 3],
            preload: None,
        };
        Powertrain {
            mass_kg: 1680.0,
            inertia_kg_m2: [[85.0, 0.0, 0.0], [0.0, 35.0, 0.0], [0.0, 0.0, 72.0]],
            mounts: [
                at([0.5, 0.4, 0.1]),
                at([0.5, -0.4, 0.1]),
                at([-0.5, 0.4, 0.1]),
                at([-0.5, -0.4, 0.1]),
            ],
            engine: None,
            torque: None,
            firing: None,
            crank_axis: [1.0, 0.0, 0.0],
            statics: None,
            held_torque_nm: None,
        }
    }

    /// A vertical force at C moves a symmetric layout in heave alone: the one-degree-of-freedom
    /// oscillator X = F / (4c₁ − ω²M + iω 4k₁), with 4 c₁ X on the frame.
    #[test]
    fn heave_under_a_force_at_c_is_the_one_dof_oscillator() {
        let p = powertrain(620.0, [0.0; 3]);
        let lin = Linearised::of(&p);
        let w = 2.0 * std::f64::consts::PI * 30.0;
        let f = 1000.0;
        let mut load = [Complex::new(0.0, 0.0); 6];
        load[2] = Complex::new(f, 0.0);
        let r = lin.respond(w, &load).unwrap();
        let k = Complex::new(4.0 * 1.2e6 - w * w * 1680.0, w * 4.0 * 620.0);
        let x = Complex::new(f, 0.0) / k;
        assert!((r.displacement[2] - x).norm() < 1e-12 * x.norm());
        for k in [0, 1, 3, 4, 5] {
            assert!(
                r.displacement[k].norm() < 1e-15,
                "{k}: {}",
                r.displacement[k]
            );
        }
        let transmitted = Complex::new(4.0 * 1.2e6, w * 4.0 * 620.0) * x;
        assert!((r.frame_wrench[2] - transmitted).norm() < 1e-9 * transmitted.norm());
        let power: f64 = r.power_w.iter().flatten().sum();
        let expected = 0.5 * w * w * 4.0 * 620.0 * x.norm_sqr();
        assert!((power - expected).abs() < 1e-9 * expected);
    }

    /// Newton for the body, whatever the mounts' rotation: the load less what the mounts
    /// pass on is the inertial force, F̂ − Ŵ = −ω² M Δq̂.
    #[test]
    fn the_load_less_the_transmitted_wrench_accelerates_the_body() {
        let p = powertrain(3000.0, [15.0, -30.0, 40.0]);
        let lin = Linearised::of(&p);
        let w = 2.0 * std::f64::consts::PI * 12.0;
        let load: [Complex; 6] =
            std::array::from_fn(|k| Complex::new(100.0 * (k as f64 + 1.0), -30.0 * k as f64));
        let r = lin.respond(w, &load).unwrap();
        let m = modal::mass_matrix(&p);
        for row in 0..6 {
            let inertial: Complex = (0..6)
                .map(|c| r.displacement[c] * (-w * w * m[(row, c)]))
                .sum();
            let residual = load[row] - r.frame_wrench[row] - inertial;
            assert!(
                residual.norm() < 1e-9 * load[row].norm().max(1.0),
                "{row}: {residual}"
            );
        }
    }
}
