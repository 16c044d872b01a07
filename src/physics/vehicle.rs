//! Kind `vehicle` (docs/physics.md §3, `vehicle`): the frame is the truck's sprung body, on
//! four suspensions and tyres, and carries the powertrain through the mounts; the road is the
//! input, at the four tyre contacts.
//!
//! The frame's coordinates are the frame channels at the powertrain's C, p = (z₀, φ₀, θ₀), so
//! the mounts see the frame as they see every other kind's; x₀, y₀, ψ₀ stay zero. Corner c at
//! (a_c, b_c) from C rises by z_c = z₀ + a_c θ₀ − b_c φ₀ (paper eq 22's rule), and
//!
//! ```text
//! M_F p̈       = Σ_c F_s,c (1, −b_c, a_c) + (Σᵢ Jᵢᵀ fᵢ)_(z, φ, θ)
//! m_u z̈_u,c   = F_t,c − F_s,c
//! F_s,c = k_s (z_u,c − z_c) + c_s (ż_u,c − ż_c),    F_t,c = k_t (r_c − z_u,c)
//! ```
//!
//! with M_F the frame's mass matrix at C (its centre of gravity G on the centre line, at C's
//! height, a_F = l − x_F ahead of C) and Σᵢ Jᵢᵀ fᵢ the mounts' reaction on the frame (the
//! negative of their force on the powertrain, §2).

use nalgebra::{DMatrix, DVector};

use super::frame::FrameState;
use super::mounts::Mount;
use super::road::Road;
use crate::simd::{Real, gather};

/// The four tyre contacts, in the order of every per-contact array: front-left, front-right,
/// rear-left, rear-right.
pub const CONTACTS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// The truck's frame without the powertrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameBody {
    /// m_F (kg).
    pub mass_kg: f64,
    /// Roll and pitch inertia [I_φF, I_θF] about the frame's own centre of gravity (kg m²).
    pub inertia_kg_m2: [f64; 2],
    /// x_F, the frame's centre of gravity behind the front axle (m).
    pub position_m: f64,
}

impl FrameBody {
    /// The frame that keeps `road`'s truck **(decision)**: the sprung body is the frame with
    /// the powertrain (mass `powertrain_kg`, roll and pitch inertia `powertrain_inertia`) in
    /// it, of the corners' 4·m_s unless the frame's mass is given (`mass_kg`); its centre of
    /// gravity is midway between the axles unless the frame's own is given (`position_m`), and
    /// its inertia about that centre is that of its mass split between the axles (a dynamic
    /// index of 1).
    /// The values may be non-positive for a powertrain too heavy for the corners; the model
    /// check refuses them.
    pub fn keeping_the_corners(
        road: &Road,
        powertrain_kg: f64,
        powertrain_inertia: [f64; 2],
        mass_kg: Option<f64>,
        position_m: Option<f64>,
    ) -> Self {
        let mass_kg = mass_kg.unwrap_or(4.0 * road.quarter.sprung_mass_kg - powertrain_kg);
        let sprung = mass_kg + powertrain_kg;
        let (half_l, half_t) = (road.wheelbase_m / 2.0, road.track_m / 2.0);
        let l = road.powertrain_behind_front_m;
        let position_m = position_m.unwrap_or((sprung * half_l - powertrain_kg * l) / mass_kg);
        let centre = (mass_kg * position_m + powertrain_kg * l) / sprung;
        // A dynamic index of 1: the pitch inertia about the centre is that of the sprung mass
        // split between the axles, m·a·b with a, b the centre's distances to them.
        let pitch = sprung * centre * (road.wheelbase_m - centre)
            - powertrain_inertia[1]
            - powertrain_kg * (l - centre).powi(2)
            - mass_kg * (position_m - centre).powi(2);
        let roll = sprung * half_t * half_t - powertrain_inertia[0];
        Self {
            mass_kg,
            inertia_kg_m2: [roll, pitch],
            position_m,
        }
    }
}

/// The truck around the powertrain: the road and corners of kind `road`, and the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// The road and the corners (suspensions, tyres, wheels), as kind `road` has them.
    pub road: Road,
    /// The frame between the corners.
    pub frame: FrameBody,
}

impl Vehicle {
    /// (a_c, b_c) of each contact from C (m), in the order of [`CONTACTS`].
    pub fn corners_m(&self) -> [[f64; 2]; 4] {
        let front = self.road.powertrain_behind_front_m;
        let rear = front - self.road.wheelbase_m;
        let left = self.road.track_m / 2.0;
        [[front, left], [front, -left], [rear, left], [rear, -left]]
    }

    /// M_F, the frame's mass matrix at C in (z₀, φ₀, θ₀) (kg, kg m, kg m²).
    pub fn frame_mass_matrix(&self) -> [[f64; 3]; 3] {
        let m = self.frame.mass_kg;
        let a = self.road.powertrain_behind_front_m - self.frame.position_m;
        let [roll, pitch] = self.frame.inertia_kg_m2;
        [
            [m, 0.0, m * a],
            [0.0, roll, 0.0],
            [m * a, 0.0, pitch + m * a * a],
        ]
    }

    /// The truck's energy at one instant (J): the frame's and the wheels' kinetic energy, and
    /// the elastic energy of the suspensions and of the tyres, with the road at `road_m`
    /// under the contacts.
    pub fn energy_j(&self, s: &ChassisState, road_m: [f64; 4]) -> TruckEnergy {
        let mf = self.frame_mass_matrix();
        let mut kinetic = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                kinetic += 0.5 * s.pd[r] * mf[r][c] * s.pd[c];
            }
        }
        let q = &self.road.quarter;
        let mut suspension = 0.0;
        let mut tyres = 0.0;
        for (c, [a, b]) in self.corners_m().into_iter().enumerate() {
            kinetic += 0.5 * q.unsprung_mass_kg * s.zud[c] * s.zud[c];
            let corner = s.p[0] + a * s.p[2] - b * s.p[1];
            suspension += 0.5 * q.suspension_stiffness_n_m * (s.zu[c] - corner).powi(2);
            tyres += 0.5 * q.tyre_stiffness_n_m * (road_m[c] - s.zu[c]).powi(2);
        }
        TruckEnergy {
            kinetic_j: kinetic,
            suspension_j: suspension,
            tyres_j: tyres,
        }
    }
}

impl Vehicle {
    /// The linearised truck carrying a powertrain of mass `mass_kg` and inertia tensor
    /// `inertia_kg_m2` on `mounts` taken at c₁ and k₁ per axis, the suspension as given: the
    /// mass, damping and stiffness matrices over the 13 coordinates (q, p, z_u).
    pub fn linear_system(
        &self,
        mass_kg: f64,
        inertia_kg_m2: &[[f64; 3]; 3],
        mounts: &[Mount; 4],
    ) -> [DMatrix<f64>; 3] {
        const N: usize = 13;
        let mut m = DMatrix::zeros(N, N);
        let mut c = DMatrix::zeros(N, N);
        let mut k = DMatrix::zeros(N, N);
        for i in 0..3 {
            m[(i, i)] = mass_kg;
            for j in 0..3 {
                m[(3 + i, 3 + j)] = inertia_kg_m2[i][j];
            }
        }
        let mf = self.frame_mass_matrix();
        for i in 0..3 {
            for j in 0..3 {
                m[(6 + i, 6 + j)] = mf[i][j];
            }
        }
        let q = &self.road.quarter;
        for corner in 0..4 {
            m[(9 + corner, 9 + corner)] = q.unsprung_mass_kg;
            k[(9 + corner, 9 + corner)] += q.tyre_stiffness_n_m;
        }
        // A mount's deformation along its own axes Rᵀ J(q − q₀) with q₀ = (0, 0, z₀, φ₀, θ₀, 0):
        // B = [Rᵀ J, −Rᵀ J S].
        for mount in mounts {
            let jac = mount.local_jacobian();
            for (axis, row) in jac.iter().enumerate() {
                let mut b = DVector::zeros(N);
                for col in 0..6 {
                    b[col] = row[col];
                }
                for (p, col) in [2, 3, 4].into_iter().enumerate() {
                    b[6 + p] = -row[col];
                }
                let law = &mount.axes[axis];
                k += &b * b.transpose() * mount.operating_stiffness(axis);
                c += &b * b.transpose() * law.k1;
            }
        }
        // A suspension's stretch z_u,c − (z₀ + a_c θ₀ − b_c φ₀).
        for (corner, [a, bc]) in self.corners_m().into_iter().enumerate() {
            let mut s = DVector::zeros(N);
            s[9 + corner] = 1.0;
            s[6] = -1.0;
            s[7] = bc;
            s[8] = -a;
            k += &s * s.transpose() * q.suspension_stiffness_n_m;
            c += &s * s.transpose() * q.suspension_damping_n_s_m;
        }
        [m, c, k]
    }

    /// The modes of [`Vehicle::linear_system`], each as (frequency |λ|/2π (Hz), damping ratio
    /// −Re λ/|λ|) over the eigenvalues λ of the first-order system, a complex pair once (an
    /// overdamped mode's two real eigenvalues twice), by ascending frequency; a rigid mode
    /// (|λ| at rounding level, e.g. an axis without stiffness) has frequency 0 and ratio NaN.
    /// `None` when the system is not finite or its eigenvalues do not converge.
    pub fn modes(
        &self,
        mass_kg: f64,
        inertia_kg_m2: &[[f64; 3]; 3],
        mounts: &[Mount; 4],
    ) -> Option<Vec<(f64, f64)>> {
        let [m, c, k] = self.linear_system(mass_kg, inertia_kg_m2, mounts);
        let n = m.nrows();
        let inv = m.try_inverse()?;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-&inv * k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&inv * c));
        if !a.iter().all(|x| x.is_finite()) {
            return None;
        }
        // A bound on the iterations, so that no input can keep the model check waiting.
        let schur = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, 100_000)?;
        let eigenvalues = schur.complex_eigenvalues();
        let largest = eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max);
        if !largest.is_finite() {
            return None;
        }
        let mut modes: Vec<(f64, f64)> = eigenvalues
            .iter()
            .filter(|l| l.im >= 0.0)
            .map(|l| {
                if l.norm() <= 1e-9 * largest {
                    (0.0, f64::NAN)
                } else {
                    (l.norm() / (2.0 * std::f64::consts::PI), -l.re / l.norm())
                }
            })
            .collect();
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        Some(modes)
    }

    /// The least damped of [`Vehicle::modes`] that oscillate or decay (rigid modes left
    /// out): its damping ratio and frequency (Hz).
    pub fn least_damped_mode(
        &self,
        mass_kg: f64,
        inertia_kg_m2: &[[f64; 3]; 3],
        mounts: &[Mount; 4],
    ) -> Option<(f64, f64)> {
        self.modes(mass_kg, inertia_kg_m2, mounts)?
            .into_iter()
            .filter(|(_, z)| !z.is_nan())
            .map(|(f, z)| (z, f))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

/// The truck's share of a job's energy at one instant (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TruckEnergy {
    /// Kinetic energy of the frame and the four wheels.
    pub kinetic_j: f64,
    /// Elastic energy of the four suspension springs.
    pub suspension_j: f64,
    /// Elastic energy of the four tyres.
    pub tyres_j: f64,
}

/// The truck's state: the frame's p = (z₀, φ₀, θ₀) and ṗ, the wheels' z_u and ż_u (m, rad;
/// m/s, rad/s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChassisState<V = f64> {
    pub p: [V; 3],
    pub pd: [V; 3],
    pub zu: [V; 4],
    pub zud: [V; 4],
}

impl<V: Real> ChassisState<V> {
    /// Lane `i`'s state.
    pub fn lane(&self, i: usize) -> ChassisState {
        ChassisState {
            p: self.p.map(|x| x.lane(i)),
            pd: self.pd.map(|x| x.lane(i)),
            zu: self.zu.map(|x| x.lane(i)),
            zud: self.zud.map(|x| x.lane(i)),
        }
    }

    /// The sum of every component, for the step loop's one test of finiteness.
    #[inline(always)]
    pub fn sum(&self) -> V {
        let mut s = self.p[0] + self.p[1] + self.p[2] + self.pd[0] + self.pd[1] + self.pd[2];
        for c in 0..4 {
            s += self.zu[c] + self.zud[c];
        }
        s
    }
}

/// One evaluation of the truck's right-hand side.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChassisRates<V = f64> {
    /// p̈ (m/s², rad/s²).
    pub pdd: [V; 3],
    /// z̈_u per contact (m/s²).
    pub zudd: [V; 4],
    /// The road's power F_t,c ṙ_c at each contact (W).
    pub road_power_w: [V; 4],
    /// The suspension damper's dissipation c_s (ż_u,c − ż_c)² at each corner (W).
    pub damper_power_w: [V; 4],
    /// The power of the drive torque's counter-moment on the frame, −M φ̇₀ (W).
    pub torque_power_w: V,
}

/// The truck's work integrals, integrated with the motion (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChassisLedger<V = f64> {
    /// W_c = ∫ F_t,c ṙ_c dt: the road's work at each contact.
    pub road_work_j: [V; 4],
    /// ∫ c_s (ż_u,c − ż_c)² dt: each suspension damper's heat.
    pub damper_heat_j: [V; 4],
    /// ∫ −M φ̇₀ dt: the work of the drive torque's counter-moment on the frame (with the
    /// powertrain's ∫ M φ̇ dt, the torque's whole work).
    pub torque_work_j: V,
}

impl<V: Real> ChassisLedger<V> {
    /// self += w · (rates' powers), each term one fused multiply-add as in the powertrain's
    /// ledger.
    #[inline(always)]
    pub fn add(&mut self, w: f64, r: &ChassisRates<V>) {
        let w = V::splat(w);
        for c in 0..4 {
            self.road_work_j[c] = r.road_power_w[c].mul_add(w, self.road_work_j[c]);
            self.damper_heat_j[c] = r.damper_power_w[c].mul_add(w, self.damper_heat_j[c]);
        }
        self.torque_work_j = r.torque_power_w.mul_add(w, self.torque_work_j);
    }

    /// Lane `i`'s ledger.
    pub fn lane(&self, i: usize) -> ChassisLedger {
        ChassisLedger {
            road_work_j: self.road_work_j.map(|x| x.lane(i)),
            damper_heat_j: self.damper_heat_j.map(|x| x.lane(i)),
            torque_work_j: self.torque_work_j.lane(i),
        }
    }
}

/// The truck's dynamics, with what does not change during a job precomputed; one job, or
/// several side by side.
#[derive(Debug, Clone)]
pub struct Chassis<V = f64> {
    /// M_F⁻¹ (1/kg, 1/(kg m), 1/(kg m²)).
    inv_frame_mass: [[V; 3]; 3],
    /// a_c, b_c per contact (m).
    corner_a: [V; 4],
    corner_b: [V; 4],
    /// k_s (N/m), c_s (N s/m), k_t (N/m), 1/m_u (1/kg).
    suspension_stiffness: V,
    suspension_damping: V,
    tyre_stiffness: V,
    inv_unsprung: V,
}

impl Vehicle {
    /// The vehicle's dynamics, one job.
    fn dynamics(&self) -> [f64; 19] {
        // M_F⁻¹ in closed form: the (z₀, θ₀) block's determinant is m_F·I_θF, so for a checked
        // frame (m_F, I > 0) no cancellation can make it singular.
        let m = self.frame.mass_kg;
        let [roll, pitch] = self.frame.inertia_kg_m2;
        let a = self.road.powertrain_behind_front_m - self.frame.position_m;
        let corners = self.corners_m();
        let q = &self.road.quarter;
        [
            1.0 / m + a * a / pitch,
            0.0,
            -a / pitch,
            0.0,
            1.0 / roll,
            0.0,
            -a / pitch,
            0.0,
            1.0 / pitch,
            corners[0][0],
            corners[1][0],
            corners[2][0],
            corners[3][0],
            corners[0][1],
            corners[1][1],
            corners[2][1],
            corners[3][1],
            q.suspension_stiffness_n_m,
            q.suspension_damping_n_s_m,
        ]
    }
}

impl<V: Real> Chassis<V> {
    /// The trucks of several jobs, lane i from `jobs[i]`, padded with the last.
    pub fn side_by_side(jobs: &[Vehicle]) -> Self {
        let d: [V; 19] = gather(jobs, Vehicle::dynamics);
        let [tyre, unsprung] = gather(jobs, |v: &Vehicle| {
            [
                v.road.quarter.tyre_stiffness_n_m,
                1.0 / v.road.quarter.unsprung_mass_kg,
            ]
        });
        Self {
            inv_frame_mass: [[d[0], d[1], d[2]], [d[3], d[4], d[5]], [d[6], d[7], d[8]]],
            corner_a: [d[9], d[10], d[11], d[12]],
            corner_b: [d[13], d[14], d[15], d[16]],
            suspension_stiffness: d[17],
            suspension_damping: d[18],
            tyre_stiffness: tyre,
            inv_unsprung: unsprung,
        }
    }

    /// The frame's motion at C as the mounts see it, from the truck's state: q₀ = (0, 0, z₀,
    /// φ₀, θ₀, 0) and its rate.
    #[inline(always)]
    pub fn frame_state(s: &ChassisState<V>, out: &mut FrameState<V>) {
        for k in 0..3 {
            out.q0[2 + k] = s.p[k];
            out.qd0[2 + k] = s.pd[k];
        }
    }

    /// Evaluates the truck's right-hand side at state `s`, with the road `road` under the
    /// contacts (r_c in `q0[c]`, ṙ_c in `qd0[c]`), the mounts' reaction on the frame
    /// `mounts` = (Σᵢ Jᵢᵀ fᵢ) in (z, φ, θ) and the drive torque M (N m) that the powertrain
    /// takes on its roll coordinate, writing into `out`. The driveline hands the frame the
    /// torque's counter-moment −M about x (through the driven axle) **(decision)**, so the
    /// truck as a whole takes no external roll moment from its own engine.
    #[inline(always)]
    pub fn rates(
        &self,
        s: &ChassisState<V>,
        road: &FrameState<V>,
        mounts: [V; 3],
        torque_nm: V,
        out: &mut ChassisRates<V>,
    ) {
        let mut force = mounts;
        force[1] -= torque_nm;
        out.torque_power_w = -(torque_nm * s.pd[1]);
        for c in 0..4 {
            let (a, b) = (self.corner_a[c], self.corner_b[c]);
            let corner = a.mul_add(s.p[2], s.p[0]) - b * s.p[1];
            let corner_rate = a.mul_add(s.pd[2], s.pd[0]) - b * s.pd[1];
            let relative_rate = s.zud[c] - corner_rate;
            let suspension = self
                .suspension_stiffness
                .mul_add(s.zu[c] - corner, self.suspension_damping * relative_rate);
            let tyre = self.tyre_stiffness * (road.q0[c] - s.zu[c]);
            out.zudd[c] = (tyre - suspension) * self.inv_unsprung;
            force[0] += suspension;
            force[1] -= b * suspension;
            force[2] = a.mul_add(suspension, force[2]);
            out.road_power_w[c] = tyre * road.qd0[c];
            out.damper_power_w[c] = self.suspension_damping * relative_rate * relative_rate;
        }
        for r in 0..3 {
            let row = &self.inv_frame_mass[r];
            out.pdd[r] = row[2].mul_add(force[2], row[1].mul_add(force[1], row[0] * force[0]));
        }
    }
}

/// The mounts' reaction on the frame, Σᵢ Jᵢᵀ fᵢ in (z, φ, θ), for mount forces `force_n` of
/// mounts at `positions_m` (paper eqs 20–22 transposed).
#[inline(always)]
pub fn mounts_on_frame<V: Real>(positions_m: [&[V; 3]; 4], force_n: &[[V; 3]; 4]) -> [V; 3] {
    let zero = V::splat(0.0);
    let mut g = [zero; 3];
    for (&[a, b, c], f) in positions_m.into_iter().zip(force_n) {
        g[0] += f[2];
        g[1] += c.mul_add(f[1], -(b * f[2]));
        g[2] += a.mul_add(f[2], -(c * f[0]));
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::road::QuarterCar;

    fn truck() -> Road {
        Road {
            gd_n0_m3: 256e-6,
            speed_m_s: 60.0 / 3.6,
            wheelbase_m: 4.5,
            track_m: 2.0,
            powertrain_behind_front_m: 1.2,
            quarter: QuarterCar {
                sprung_mass_kg: 2500.0,
                unsprung_mass_kg: 450.0,
                tyre_stiffness_n_m: 1.8e6,
                suspension_stiffness_n_m: 3.0e5,
                suspension_damping_n_s_m: 1.2e4,
            },
            band_hz: (0.18, 47.2),
        }
    }

    /// The frame that keeps the corners, with the powertrain locked to it at C, has the
    /// corners' mass, centre and inertia: worked by hand in physics.md for the defaults.
    #[test]
    fn the_default_frame_with_the_powertrain_is_the_corners_truck() {
        let road = truck();
        let f = FrameBody::keeping_the_corners(&road, 1680.0, [85.0, 35.0], None, None);
        assert_eq!(f.mass_kg, 8320.0);
        assert!((f.position_m - 20484.0 / 8320.0).abs() < 1e-12);
        assert!((f.inertia_kg_m2[0] - 9915.0).abs() < 1e-9);
        // 50 625 − 35 − 1680·1.05² − 8320·(2.4620… − 2.25)².
        let expected = 50625.0 - 35.0 - 1852.2 - 8320.0 * (20484.0f64 / 8320.0 - 2.25).powi(2);
        assert!((f.inertia_kg_m2[1] - expected).abs() < 1e-9);
        // The whole sprung body about mid-wheelbase: frame + powertrain point mass and inertia.
        let v = Vehicle { road, frame: f };
        let m = v.frame_mass_matrix();
        let a_mid = 1.2 - 2.25; // mid-wheelbase, from C
        let total_mass = m[0][0] + 1680.0;
        // First moment about C of the sprung body: m_F a_F (+ 0 for the powertrain at C).
        let centre = m[0][2] / total_mass;
        assert!((total_mass - 10_000.0).abs() < 1e-9);
        assert!((centre - a_mid).abs() < 1e-12);
        let pitch_about_mid = m[2][2] + 35.0 - total_mass * a_mid * a_mid;
        assert!((pitch_about_mid - 10_000.0 * 2.25 * 2.25).abs() < 1e-7);
    }

    /// A frame of a given mass keeps the sprung body's centre midway and its dynamic index of
    /// 1, with the sprung mass now frame + powertrain; a given centre of the frame keeps the
    /// index about the sprung body's centre wherever that falls.
    #[test]
    fn a_given_frame_mass_or_centre_keeps_the_corners_truck_around_it() {
        let road = truck();
        let (m, l, half) = (12_000.0, 1.2, 2.25);
        for position in [None, Some(3.0)] {
            let f = FrameBody::keeping_the_corners(&road, m, [85.0, 35.0], Some(8000.0), position);
            assert_eq!(f.mass_kg, 8000.0);
            let total = 8000.0 + m;
            let centre = (8000.0 * f.position_m + m * l) / total;
            if position.is_none() {
                // (20 000 · 2.25 − 12 000 · 1.2) / 8000.
                assert!((f.position_m - 3.825).abs() < 1e-12);
                assert!((centre - half).abs() < 1e-12);
            } else {
                assert_eq!(f.position_m, 3.0);
            }
            let pitch_about_centre = f.inertia_kg_m2[1]
                + 8000.0 * (f.position_m - centre).powi(2)
                + 35.0
                + m * (l - centre).powi(2);
            // Dynamic index I/(m·a·b) = 1, a and b the centre's distances to the axles.
            let index = pitch_about_centre / (total * centre * (2.0 * half - centre));
            assert!((index - 1.0).abs() < 1e-12, "{index}");
            assert!((f.inertia_kg_m2[0] + 85.0 - total).abs() < 1e-9);
        }
    }

    /// A frame heaving and pitching as a rigid body with the wheels following its corners
    /// stretches no suspension; the tyres then carry the road's difference.
    #[test]
    fn a_rigid_motion_of_frame_and_wheels_loads_only_the_tyres() {
        let road = truck();
        let v = Vehicle {
            road,
            frame: FrameBody::keeping_the_corners(&road, 1680.0, [85.0, 35.0], None, None),
        };
        let chassis = Chassis::<f64>::side_by_side(&[v]);
        let p = [0.01, 0.002, -0.003];
        let zu = v.corners_m().map(|[a, b]| p[0] + a * p[2] - b * p[1]);
        let s = ChassisState {
            p,
            pd: [0.0; 3],
            zu,
            zud: [0.0; 4],
        };
        let road_state = FrameState::default();
        let mut out = ChassisRates::default();
        chassis.rates(&s, &road_state, [0.0; 3], 0.0, &mut out);
        for c in 0..4 {
            let expected = -1.8e6 * zu[c] / 450.0;
            assert!((out.zudd[c] - expected).abs() < 1e-9 * expected.abs());
        }
        assert!(out.pdd.iter().all(|a| a.abs() < 1e-9), "{:?}", out.pdd);
        let e = v.energy_j(&s, [0.0; 4]);
        assert!(e.suspension_j < 1e-20);
        let tyres: f64 = zu.iter().map(|z| 0.5 * 1.8e6 * z * z).sum();
        assert!((e.tyres_j - tyres).abs() < 1e-12 * tyres);
    }
}
