//! Modal analysis of the linearised system (docs/physics.md §6): K φ = ω² M φ with
//! K = Σᵢ Jᵢᵀ Rᵢ diag(c₁ᵢ) Rᵢᵀ Jᵢ (Rᵢ an inclined mount's orientation), natural frequencies
//! ascending, mode shapes, each mode's kinetic-energy distribution over the six coordinates,
//! and what a mount engineer reads from them: the decoupling of each coordinate, the
//! torque-roll axis and the elastic centre. With a static position (docs/physics.md §13) the
//! system is linearised there: each rate is c₁ + 2c₂d_s + 3c₃d_s² at the static deformation.
//!
//! nalgebra has no generalised eigensolver: with M = L Lᵀ (Cholesky), the problem becomes the
//! symmetric (L⁻¹ K L⁻ᵀ) y = ω² y, and φ = L⁻ᵀ y.

use nalgebra::{Matrix2, Matrix3, Matrix6, RowVector2, SymmetricEigen, Vector3, Vector6};

use super::eom::Powertrain;
use super::statics::StaticPosition;

/// The modes of a powertrain, ascending in frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Natural frequencies (Hz), ascending.
    pub frequencies_hz: [f64; 6],
    /// Mode shapes: `shapes[m]` is mode m's φ over the six coordinates, mass-normalised
    /// (φᵀ M φ = 1), its largest component positive.
    pub shapes: [[f64; 6]; 6],
    /// Kinetic-energy share of coordinate k in mode m (percent; each row sums to 100):
    /// φₖ (M φ)ₖ / φᵀ M φ.
    pub energy_pct: [[f64; 6]; 6],
    /// The torque-roll axis e = I⁻¹n / |I⁻¹n| for the crank axis n (docs/physics.md §6): the
    /// axis a free body turns about under a torque about the crank.
    pub torque_roll_axis: [f64; 3],
    /// The elastic centre (m from C): the point of the plane through C across the crank axis
    /// through which a force in that plane moves the powertrain without rolling it
    /// ([`elastic_centre`]); `None` where the plane's stiffness is singular.
    pub elastic_centre_m: Option<[f64; 3]>,
    /// The static position the modes are linearised about, with `[statics]`.
    pub statics: Option<StaticPosition>,
}

impl Modes {
    /// The natural frequency of the mode with the most of its kinetic energy in z (Hz): the
    /// paper's 9–11 Hz vertical (bounce) resonance.
    pub fn vertical_hz(&self) -> f64 {
        self.frequencies_hz[self.mode_of(2)]
    }

    /// The mode holding the largest share of its kinetic energy in coordinate `k` (0 … 5 for
    /// x, y, z, roll, pitch, yaw): the mode `k` dominates.
    pub fn mode_of(&self, k: usize) -> usize {
        (0..6)
            .max_by(|&a, &b| self.energy_pct[a][k].total_cmp(&self.energy_pct[b][k]))
            .expect("six modes")
    }

    /// The natural frequency of the mode coordinate `k` dominates (Hz).
    pub fn frequency_of(&self, k: usize) -> f64 {
        self.frequencies_hz[self.mode_of(k)]
    }

    /// The decoupling of coordinate `k`: its share of the kinetic energy of the mode it
    /// dominates (percent; 100 for a pure mode).
    pub fn decoupling_pct(&self, k: usize) -> f64 {
        self.energy_pct[self.mode_of(k)][k]
    }

    /// The smallest decoupling over the six coordinates (percent).
    pub fn decoupling_min_pct(&self) -> f64 {
        (0..6)
            .map(|k| self.decoupling_pct(k))
            .fold(f64::INFINITY, f64::min)
    }

    /// The angle between the torque-roll axis and the rotation axis of the roll mode, the
    /// mode roll dominates (degrees, 0 … 90; 0 when the roll mode turns about the TRA).
    pub fn tra_roll_angle_deg(&self) -> f64 {
        let phi = &self.shapes[self.mode_of(3)];
        let axis = [phi[3], phi[4], phi[5]];
        let norm = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
        let e = &self.torque_roll_axis;
        let cos = (axis[0] * e[0] + axis[1] * e[1] + axis[2] * e[2]).abs() / norm;
        cos.min(1.0).acos().to_degrees()
    }

    /// The coordinate holding the largest share of mode `m`'s kinetic energy (0 … 5).
    pub fn dominant(&self, m: usize) -> usize {
        (0..6)
            .max_by(|&a, &b| self.energy_pct[m][a].total_cmp(&self.energy_pct[m][b]))
            .expect("six coordinates")
    }
}

/// M_mass = diag(M, M, M) ⊕ I, the inertia tensor.
pub fn mass_matrix(powertrain: &Powertrain) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    for k in 0..3 {
        m[(k, k)] = powertrain.mass_kg;
    }
    for r in 0..3 {
        for c in 0..3 {
            m[(3 + r, 3 + c)] = powertrain.inertia_kg_m2[r][c];
        }
    }
    m
}

/// K = Σᵢ Jᵢᵀ Rᵢ diag(kᵢ) Rᵢᵀ Jᵢ: the stiffness about the mounts' static state, each mount's
/// rates along its own axes (the rows of Rᵢᵀ Jᵢ): kᵢ = c₁ᵢ at zero deformation, or the
/// operating-point rate about a static position ([`crate::physics::mounts::Mount::operating_stiffness`]).
pub fn stiffness_matrix(powertrain: &Powertrain) -> Matrix6<f64> {
    let mut k = Matrix6::zeros();
    for mount in &powertrain.mounts {
        let j = mount.local_jacobian();
        for (axis, row) in j.iter().enumerate() {
            let c1 = mount.operating_stiffness(axis);
            let r = Vector6::from_row_slice(row);
            k += c1 * r * r.transpose();
        }
    }
    k
}

/// e = I⁻¹n / |I⁻¹n|: the torque-roll axis of the inertia tensor `inertia_kg_m2` for the
/// crank axis `crank` (a unit vector).
pub fn torque_roll_axis(inertia_kg_m2: &[[f64; 3]; 3], crank: [f64; 3]) -> [f64; 3] {
    let inv = Matrix3::from_fn(|r, c| inertia_kg_m2[r][c])
        .try_inverse()
        .expect("a validated inertia tensor is positive definite");
    let e = inv * Vector3::from(crank);
    let e = e / e.norm();
    [e[0], e[1], e[2]]
}

/// The elastic centre of the stiffness `k` for the crank axis `crank` (a unit vector; m from
/// C), when it has one (docs/physics.md §6): the point of the plane through C across the crank
/// through which a force in that plane moves the body without rolling it about the crank.
///
/// In a right-handed basis (n, p, q) a force (F_p, F_q) through r = r_p p + r_q q puts the
/// moment r_q F_p − r_p F_q about n (the moments of [`super::mounts::generalised_force`],
/// f × r), and a translation t of the plane answers with the forces K₂ t and the roll moment
/// [K_φp K_φq] t. No roll for every force means [r_q, −r_p] = [K_φp K_φq] K₂⁻¹. `None` when
/// K₂, the plane's translational stiffness, is singular.
pub fn elastic_centre(k: &Matrix6<f64>, crank: [f64; 3]) -> Option<[f64; 3]> {
    let n = Vector3::from(crank);
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let p = n.cross(&helper).normalize();
    let q = n.cross(&p);
    let basis = Matrix3::from_columns(&[n, p, q]);
    // Translations and rotations turn alike: each block of K as Bᵀ K B.
    let ktt = basis.transpose() * k.fixed_view::<3, 3>(0, 0) * basis;
    let krt = basis.transpose() * k.fixed_view::<3, 3>(3, 0) * basis;
    let k2 = Matrix2::new(ktt[(1, 1)], ktt[(1, 2)], ktt[(2, 1)], ktt[(2, 2)]);
    let scale = k2.norm();
    if !(scale.is_finite() && k2.determinant().abs() > 1e-12 * scale * scale) {
        return None;
    }
    let roll = RowVector2::new(krt[(0, 1)], krt[(0, 2)]) * k2.try_inverse()?;
    let (r_q, r_p) = (roll[0], -roll[1]);
    let centre = p * r_p + q * r_q;
    centre
        .iter()
        .all(|x| x.is_finite())
        .then(|| [centre[0], centre[1], centre[2]])
}

/// Solves the generalised eigenproblem of `powertrain`, whose mass matrix is positive
/// definite (a checked model's is); the engine and the torque do not enter.
pub fn modes(powertrain: &Powertrain) -> Modes {
    let m = mass_matrix(powertrain);
    let k = stiffness_matrix(powertrain);
    let l = m
        .cholesky()
        .expect("a validated model has a positive definite mass matrix")
        .l();
    let l_inv = l
        .try_inverse()
        .expect("a Cholesky factor of a positive definite matrix is invertible");
    let a = l_inv * k * l_inv.transpose();
    // Symmetrise what rounding left unsymmetric.
    let a = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));

    let mut frequencies_hz = [0.0; 6];
    let mut shapes = [[0.0; 6]; 6];
    let mut energy_pct = [[0.0; 6]; 6];
    for (slot, &i) in order.iter().enumerate() {
        // A stiffness-free direction may come out a rounding error below zero.
        let lambda = eig.eigenvalues[i].max(0.0);
        frequencies_hz[slot] = lambda.sqrt() / (2.0 * std::f64::consts::PI);
        let phi = l_inv.transpose() * eig.eigenvectors.column(i);
        let m_phi = m * phi;
        let total = phi.dot(&m_phi);
        // Sign convention: the largest component positive, so shapes are reproducible.
        let big = (0..6)
            .max_by(|&a, &b| phi[a].abs().total_cmp(&phi[b].abs()))
            .expect("six coordinates");
        let sign = if phi[big] < 0.0 { -1.0 } else { 1.0 };
        for c in 0..6 {
            shapes[slot][c] = sign * phi[c] / total.sqrt();
            energy_pct[slot][c] = 100.0 * phi[c] * m_phi[c] / total;
        }
    }
    Modes {
        frequencies_hz,
        shapes,
        energy_pct,
        torque_roll_axis: torque_roll_axis(&powertrain.inertia_kg_m2, powertrain.crank_axis),
        elastic_centre_m: elastic_centre(&k, powertrain.crank_axis),
        statics: powertrain.statics,
    }
}
