//! One mount: where it sits, how it deforms when the powertrain and the frame move (paper
//! eqs 20–22), and the Kelvin force it answers with (paper eqs 26–27).
//!
//! A mount may be inclined (docs/physics.md §2, orientation): its laws act along its own axes
//! u, v, w, the columns of a rotation R, so the law sees Rᵀ dᵢ and the powertrain R fᵢ. A mount
//! parallel to the body axes carries no rotation at all, so its arithmetic is exactly that of
//! the unrotated model (multiplying by an identity would not be: −0.0 and fused products).
//!
//! A mount may carry a static preload (docs/physics.md §13, the static position): its laws are
//! then evaluated at the static deformation plus the dynamic one, less the static force, and a
//! travel limit (a stop) on any of its axes. A mount without either carries neither, so its
//! arithmetic is today's.
//!
//! Generic over [`Real`]: `Mount` is one job's mount, `Mount<Lanes<L>>` the same mount of L
//! jobs side by side.

use crate::simd::{Real, gather};

/// The force law of one mount along one of its axes (docs/physics.md §2):
/// f = c₁d + c₂d² + c₃d³ + k₁v + k₂v|v|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KelvinLaw<V = f64> {
    /// Linear stiffness c₁ (N/m).
    pub c1: V,
    /// Quadratic stiffness c₂ (N/m²).
    pub c2: V,
    /// Cubic stiffness c₃ (N/m³).
    pub c3: V,
    /// Linear damping k₁ (N s/m).
    pub k1: V,
    /// Quadratic damping k₂ (N s²/m²).
    pub k2: V,
}

impl<V: Real> KelvinLaw<V> {
    /// Elastic force c₁d + c₂d² + c₃d³ (N) at deformation `d` (m).
    #[inline(always)]
    pub fn elastic(&self, d: V) -> V {
        d * d.mul_add(d.mul_add(self.c3, self.c2), self.c1)
    }

    /// Damping force k₁v + k₂v|v| (N) at deformation rate `v` (m/s).
    #[inline(always)]
    pub fn damping(&self, v: V) -> V {
        v * self.k2.mul_add(v.abs(), self.k1)
    }
}

impl KelvinLaw {
    /// Elastic energy stored at deformation `d`: ∫₀ᵈ f_el = c₁d²/2 + c₂d³/3 + c₃d⁴/4 (J).
    pub fn elastic_energy(&self, d: f64) -> f64 {
        d * d * (self.c1 / 2.0 + d * (self.c2 / 3.0 + d * self.c3 / 4.0))
    }

    /// Elastic energy of a dynamic deformation `d` about the static deformation `ds` (m), the
    /// static force's work taken out: ∫ from ds to ds + d of (f_el − f_el(ds)), expanded so
    /// that a small `d` keeps its digits:
    /// d² [c₁/2 + c₂(ds + d/3) + c₃(3ds²/2 + ds d + d²/4)] (J).
    pub fn elastic_energy_about(&self, ds: f64, d: f64) -> f64 {
        let c2 = self.c2 * (ds + d / 3.0);
        let c3 = self.c3 * (1.5 * ds * ds + ds * d + d * d / 4.0);
        d * d * (self.c1 / 2.0 + c2 + c3)
    }

    /// The stiffness df_el/dd = c₁ + 2c₂d + 3c₃d² at deformation `d` (N/m): the rate about
    /// a static deformation.
    pub fn stiffness_at(&self, d: f64) -> f64 {
        self.c1 + d * (2.0 * self.c2 + 3.0 * self.c3 * d)
    }
}

/// A travel limit along one local axis of a mount (docs/physics.md §13, stops): beyond the gap
/// g the stop pushes back with k_s (|d| − g) sign d, and damps with c_s ḋ while in contact. The
/// contact is smoothed over a width w = g/10 centred on the gap, so the force is exact outside
/// g ± w/2 and three times continuously differentiable in d (RK4 keeps its order across a
/// contact).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop<V = f64> {
    /// The gap g from the static position (m); > 0.
    pub gap_m: V,
    /// The stop's stiffness k_s beyond the gap (N/m); 0 on an axis without a stop.
    pub c1: V,
    /// The stop's damping c_s in contact (N s/m).
    pub k1: V,
    /// 1/w, the inverse of the smoothing width w = g/10 (1/m).
    inv_width: V,
    /// w (m).
    width_m: V,
    /// g − w/2, where contact starts (m).
    contact_m: V,
    /// g + w/2, where it is full (m).
    reach_m: V,
    /// 1/2 − g/w: u = d/w + this for d > 0.
    offset: V,
}

/// The share of the smoothing width w a stop's contact starts before the gap: contact runs
/// from g − w/2, fully engaged from g + w/2.
const STOP_WIDTH_PER_GAP: f64 = 0.1;

impl Stop {
    /// A stop at gap `gap_m` (> 0) of stiffness `c1` and damping `k1`.
    pub fn new(gap_m: f64, c1: f64, k1: f64) -> Self {
        let width_m = STOP_WIDTH_PER_GAP * gap_m;
        Self {
            gap_m,
            c1,
            k1,
            inv_width: 1.0 / width_m,
            width_m,
            contact_m: gap_m - width_m / 2.0,
            reach_m: gap_m + width_m / 2.0,
            offset: 0.5 - gap_m / width_m,
        }
    }

    /// The stop's elastic energy at deformation `d`: k_s ∫ p, the integral of its force (J).
    pub fn energy(&self, d: f64) -> f64 {
        let u = (d.abs() - self.gap_m) * self.inv_width + 0.5;
        let t = u.clamp(0.0, 1.0);
        let e = (u - 1.0).max(0.0);
        // ∫ q = t⁷/7 − t⁶/2 + t⁵/2 (1/7 at t = 1), and past the window ∫ (1/2 + e) de.
        let inside = t.powi(5) * (0.5 + t * (-0.5 + t / 7.0));
        self.c1 * self.width_m * self.width_m * (inside + e * (0.5 + e / 2.0))
    }
}

impl<V: Real> Stop<V> {
    /// Whether some lane's deformation `d` (m) has reached the stop's contact, |d| > g − w/2.
    #[inline(always)]
    pub fn touched(&self, d: V) -> bool {
        d.abs().any_greater(self.contact_m)
    }

    /// The stop's force along its axis at deformation `d` (m) and rate `v` (m/s), as
    /// (elastic, damping) (N): k_s p(|d| − g) sign d and c_s S v, with p the smoothed
    /// penetration and S ∈ [0, 1] its slope, the contact's engagement. Out of contact both are
    /// +0 exactly, what adding nothing adds (so a lane is the same computed or passed over).
    #[inline(always)]
    pub fn force(&self, d: V, v: V) -> (V, V) {
        let zero = V::splat(0.0);
        let one = V::splat(1.0);
        // u runs from 0 to 1 over the window g ± w/2 of d > 0 (t_plus, held to it) and of
        // d < 0 (t_minus); one of them is 0, as the window is clear of d = 0. No |d|, no
        // sign d: the two sides' polynomials cost less than the division sign d would.
        let t_plus = d.mul_add(self.inv_width, self.offset).max(zero).min(one);
        let t_minus = (-d).mul_add(self.inv_width, self.offset).max(zero).min(one);
        // Past the window: sign d (|d| − g − w/2), which is d less d held to ± (g + w/2).
        let past = d - d.max(-self.reach_m).min(self.reach_m);
        let p = self.width_m.mul_add(ramp(t_plus) - ramp(t_minus), past);
        let t = t_plus + t_minus;
        let t2 = t * t;
        let s = t2 * t * t.mul_add(t.mul_add(V::splat(6.0), V::splat(-15.0)), V::splat(10.0));
        (self.c1 * p, s.mul_add(self.k1 * v, zero))
    }
}

/// q(t) = t⁴(5/2 − 3t + t²) on [0, 1]: the stop's smoothed penetration over its width, q(0) = 0,
/// q(1) = 1/2, q' = S = t³(10 − 15t + 6t²) (the quintic smoothstep), q'' = S' and q''' = S''
/// vanishing at both ends. A function, not a closure: the step's kernels inline what they call.
#[inline(always)]
fn ramp<V: Real>(t: V) -> V {
    let t2 = t * t;
    t2 * t2 * t.mul_add(t - V::splat(3.0), V::splat(2.5))
}

/// A mount's static state about which its laws are evaluated (docs/physics.md §13): the static
/// deformation d_s and the elastic force f_el(d_s) along each of its own axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preload<V = f64> {
    /// d_s along u, v, w (m).
    pub deformation_m: [V; 3],
    /// f_el(d_s) along u, v, w (N): what the frame receives at rest.
    pub force_n: [V; 3],
}

/// One mount: its point on the powertrain, its orientation and its law along each of its axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount<V = f64> {
    /// rᵢ = (aᵢ, bᵢ, cᵢ) from the centre of gravity (m).
    pub position_m: [V; 3],
    /// Laws along the mount's axes u, v, w (x, y, z for a mount without a rotation).
    pub axes: [KelvinLaw<V>; 3],
    /// R = R_z(γ) R_y(β) R_x(α), `rotation[k][j]` the vehicle component k of local axis j
    /// (docs/physics.md §2); `None` for a mount whose axes are the body axes (default).
    pub rotation: Option<[[V; 3]; 3]>,
    /// The travel limit on each of its axes u, v, w, `None` on an axis without one (default):
    /// such an axis runs without any stop arithmetic.
    pub stops: [Option<Stop<V>>; 3],
    /// The static state its laws are evaluated about, with gravity or a held torque
    /// (`[statics]`); `None`: deformations are measured from the unloaded mount (default).
    pub preload: Option<Preload<V>>,
}

/// cos and sin of `deg` degrees, exact at multiples of 90° (where `to_radians` would leave
/// 6e-17 in place of 0, coupling axes a right angle keeps apart).
fn cos_sin_deg(deg: f64) -> (f64, f64) {
    let quarter = deg / 90.0;
    if quarter.fract() == 0.0 && quarter.abs() < 1e15 {
        match quarter.rem_euclid(4.0) as u8 {
            0 => (1.0, 0.0),
            1 => (0.0, 1.0),
            2 => (-1.0, 0.0),
            _ => (0.0, -1.0),
        }
    } else {
        let r = deg.to_radians();
        (r.cos(), r.sin())
    }
}

/// R = R_z(γ) R_y(β) R_x(α) for angles [α, β, γ] (degrees; each a right-handed rotation about
/// the vehicle axis it names), `None` when all three are zero: the mount's axes are the body's.
pub fn rotation(angles_deg: [f64; 3]) -> Option<[[f64; 3]; 3]> {
    if angles_deg.iter().all(|&a| a == 0.0) {
        return None;
    }
    let [(ca, sa), (cb, sb), (cg, sg)] = angles_deg.map(cos_sin_deg);
    let rx = [[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]];
    let ry = [[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]];
    let rz = [[cg, -sg, 0.0], [sg, cg, 0.0], [0.0, 0.0, 1.0]];
    Some(product(&rz, &product(&ry, &rx)))
}

/// The 3×3 product a b.
fn product(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|k| a[r][k] * b[k][c]).sum()))
}

impl<V: Real> Mount<V> {
    /// The same mount of several jobs, lane i from `jobs[i]` (padded with the last).
    pub fn side_by_side(jobs: &[Mount]) -> Self {
        let law = |j: usize| {
            let [c1, c2, c3, k1, k2] = gather(jobs, |m: &Mount| {
                let a = &m.axes[j];
                [a.c1, a.c2, a.c3, a.k1, a.k2]
            });
            KelvinLaw { c1, c2, c3, k1, k2 }
        };
        assert!(
            jobs.iter()
                .all(|m| m.rotation.is_some() == jobs[0].rotation.is_some()),
            "a batch's mounts are all rotated or all not"
        );
        let rotation = jobs[0].rotation.map(|_| {
            let r = gather(jobs, |m: &Mount| {
                let r = m.rotation.expect("checked above");
                [
                    r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
                ]
            });
            [0, 1, 2].map(|k| [r[3 * k], r[3 * k + 1], r[3 * k + 2]])
        });
        assert!(
            jobs.iter().all(
                |m| m.stops.map(|s| s.is_some()) == jobs[0].stops.map(|s| s.is_some())
                    && m.preload.is_some() == jobs[0].preload.is_some()
            ),
            "a batch's mounts have stops on the same axes and a preload, or all not"
        );
        let stops = [0, 1, 2].map(|j| {
            jobs[0].stops[j].map(|_| {
                let [
                    gap_m,
                    c1,
                    k1,
                    inv_width,
                    width_m,
                    contact_m,
                    reach_m,
                    offset,
                ] = gather(jobs, |m: &Mount| {
                    let s = &m.stops[j].expect("checked above");
                    [
                        s.gap_m,
                        s.c1,
                        s.k1,
                        s.inv_width,
                        s.width_m,
                        s.contact_m,
                        s.reach_m,
                        s.offset,
                    ]
                });
                Stop {
                    gap_m,
                    c1,
                    k1,
                    inv_width,
                    width_m,
                    contact_m,
                    reach_m,
                    offset,
                }
            })
        });
        let preload = jobs[0].preload.map(|_| {
            let [d0, d1, d2, f0, f1, f2] = gather(jobs, |m: &Mount| {
                let p = m.preload.expect("checked above");
                let (d, f) = (p.deformation_m, p.force_n);
                [d[0], d[1], d[2], f[0], f[1], f[2]]
            });
            Preload {
                deformation_m: [d0, d1, d2],
                force_n: [f0, f1, f2],
            }
        });
        Self {
            position_m: gather(jobs, |m: &Mount| m.position_m),
            axes: [law(0), law(1), law(2)],
            rotation,
            stops,
            preload,
        }
    }

    /// Whether a stop limits any of its axes.
    #[inline(always)]
    pub fn has_stops(&self) -> bool {
        self.stops.iter().any(Option::is_some)
    }

    /// Rᵀ d: a vector `d` in vehicle axes along the mount's axes u, v, w; `d` itself for a
    /// mount without a rotation.
    #[inline(always)]
    pub fn to_local(&self, d: [V; 3]) -> [V; 3] {
        // Written out, no closure: the step's kernels inline everything they call, so that it
        // is compiled with their instruction set.
        match &self.rotation {
            None => d,
            Some(r) => [
                r[2][0].mul_add(d[2], r[1][0].mul_add(d[1], r[0][0] * d[0])),
                r[2][1].mul_add(d[2], r[1][1].mul_add(d[1], r[0][1] * d[0])),
                r[2][2].mul_add(d[2], r[1][2].mul_add(d[1], r[0][2] * d[0])),
            ],
        }
    }

    /// R f: a vector `f` along the mount's axes u, v, w in vehicle axes; `f` itself for a
    /// mount without a rotation.
    #[inline(always)]
    pub fn to_vehicle(&self, f: [V; 3]) -> [V; 3] {
        match &self.rotation {
            None => f,
            Some(r) => [
                r[0][2].mul_add(f[2], r[0][1].mul_add(f[1], r[0][0] * f[0])),
                r[1][2].mul_add(f[2], r[1][1].mul_add(f[1], r[1][0] * f[0])),
                r[2][2].mul_add(f[2], r[2][1].mul_add(f[1], r[2][0] * f[0])),
            ],
        }
    }

    /// Rᵀ Jᵢ Δq: the deformation along the mount's own axes (m), or its rate.
    #[inline(always)]
    pub fn local_deformation(&self, dq: &[V; 6]) -> [V; 3] {
        self.to_local(self.deformation(dq))
    }

    /// dᵢ = Jᵢ Δq (paper eqs 20–22): the deformation (m) for a relative displacement Δq
    /// (m, rad), or the deformation rate for a relative velocity.
    #[inline(always)]
    pub fn deformation(&self, dq: &[V; 6]) -> [V; 3] {
        let [a, b, c] = self.position_m;
        [
            b.mul_add(dq[5], dq[0]) - c * dq[4],
            c.mul_add(dq[3], dq[1]) - a * dq[5],
            a.mul_add(dq[4], dq[2]) - b * dq[3],
        ]
    }
}

impl Mount {
    /// The linear rate of local axis `j` about the mount's static state (N/m): c₁ without a
    /// preload, c₁ + 2c₂d_s + 3c₃d_s² with one.
    pub fn operating_stiffness(&self, j: usize) -> f64 {
        let law = &self.axes[j];
        match &self.preload {
            None => law.c1,
            Some(p) => law.stiffness_at(p.deformation_m[j]),
        }
    }

    /// The elastic energy along local axis `j` at dynamic deformation `d` (J): the law's, about
    /// the static state when there is one, plus the stop's.
    pub fn elastic_energy(&self, j: usize, d: f64) -> f64 {
        let law = &self.axes[j];
        let own = match &self.preload {
            None => law.elastic_energy(d),
            Some(p) => law.elastic_energy_about(p.deformation_m[j], d),
        };
        match &self.stops[j] {
            None => own,
            Some(stop) => own + stop.energy(d),
        }
    }

    /// Jᵢ, the 3×6 matrix of [`Mount::deformation`].
    pub fn jacobian(&self) -> [[f64; 6]; 3] {
        jacobian(self.position_m)
    }

    /// Rᵀ Jᵢ, the 3×6 matrix of [`Mount::local_deformation`]: row j gives the deformation
    /// along local axis j (Jᵢ itself for a mount without a rotation).
    pub fn local_jacobian(&self) -> [[f64; 6]; 3] {
        let j = self.jacobian();
        match &self.rotation {
            None => j,
            Some(r) => std::array::from_fn(|a| {
                std::array::from_fn(|col| (0..3).map(|k| r[k][a] * j[k][col]).sum())
            }),
        }
    }
}

/// J for a point r = (a, b, c): the displacement of that point for body coordinates q.
pub fn jacobian([a, b, c]: [f64; 3]) -> [[f64; 6]; 3] {
    [
        [1.0, 0.0, 0.0, 0.0, -c, b],
        [0.0, 1.0, 0.0, c, 0.0, -a],
        [0.0, 0.0, 1.0, -b, a, 0.0],
    ]
}

/// Jᵀ f: the generalised force (N, N m) of a force `f` (N) applied at point `r` (m).
#[inline(always)]
pub fn generalised_force<V: Real>([a, b, c]: [V; 3], f: [V; 3]) -> [V; 6] {
    [
        f[0],
        f[1],
        f[2],
        c.mul_add(f[1], -(b * f[2])),
        a.mul_add(f[2], -(c * f[0])),
        b.mul_add(f[0], -(a * f[1])),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Jᵀf by the matrix must equal the hand-expanded form used in the step loop.
    #[test]
    fn generalised_force_is_the_transpose_of_the_kinematics() {
        let r = [0.5, -0.4, 0.1];
        let f = [3.0, -7.0, 11.0];
        let j = jacobian(r);
        let by_matrix: Vec<f64> = (0..6)
            .map(|k| (0..3).map(|i| j[i][k] * f[i]).sum())
            .collect();
        let q = generalised_force(r, f);
        for k in 0..6 {
            assert!((by_matrix[k] - q[k]).abs() < 1e-12);
        }
        // And the virtual work of f on a displacement equals Q·δq.
        let dq = [0.1, 0.2, -0.3, 0.01, -0.02, 0.03];
        let m = Mount {
            position_m: r,
            axes: [KelvinLaw {
                c1: 0.0,
                c2: 0.0,
                c3: 0.0,
                k1: 0.0,
                k2: 0.0,
            }; 3],
            rotation: None,
            stops: [None; 3],
            preload: None,
        };
        let d = m.deformation(&dq);
        let w1: f64 = (0..3).map(|i| f[i] * d[i]).sum();
        let w2: f64 = (0..6).map(|k| q[k] * dq[k]).sum();
        assert!((w1 - w2).abs() < 1e-12);
    }

    /// R_x, R_y, R_z written out as rotations of a vector, independently of [`rotation`].
    fn rotate_about(axis: usize, deg: f64, p: [f64; 3]) -> [f64; 3] {
        let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut out = p;
        out[i] = c * p[i] - s * p[j];
        out[j] = s * p[i] + c * p[j];
        out
    }

    #[test]
    fn rotation_is_z_after_y_after_x_and_right_angles_are_exact() {
        let angles = [20.0, -35.0, 110.0];
        let r = rotation(angles).unwrap();
        for (j, e) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            .into_iter()
            .enumerate()
        {
            let expected = rotate_about(
                2,
                angles[2],
                rotate_about(1, angles[1], rotate_about(0, angles[0], e)),
            );
            for k in 0..3 {
                assert!((r[k][j] - expected[k]).abs() < 1e-15, "{r:?}");
            }
        }
        // 90° about z: u is the vehicle's y, v its −x, exactly.
        assert_eq!(
            rotation([0.0, 0.0, 90.0]),
            Some([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        );
        assert_eq!(rotation([0.0, -0.0, 0.0]), None);
    }

    #[test]
    fn local_axes_round_trip_and_the_local_jacobian_is_rt_j() {
        let law = KelvinLaw {
            c1: 0.0,
            c2: 0.0,
            c3: 0.0,
            k1: 0.0,
            k2: 0.0,
        };
        let m = Mount {
            position_m: [0.5, -0.4, 0.1],
            axes: [law; 3],
            rotation: rotation([10.0, 25.0, -40.0]),
            stops: [None; 3],
            preload: None,
        };
        let f = [3.0, -7.0, 11.0];
        let back = m.to_local(m.to_vehicle(f));
        for k in 0..3 {
            assert!((back[k] - f[k]).abs() < 1e-13);
        }
        let dq = [0.1, 0.2, -0.3, 0.01, -0.02, 0.03];
        let d = m.local_deformation(&dq);
        let j = m.local_jacobian();
        for a in 0..3 {
            let by_matrix: f64 = (0..6).map(|k| j[a][k] * dq[k]).sum();
            assert!((by_matrix - d[a]).abs() < 1e-14);
        }
        // The virtual work of the local force is that of R f at the point.
        let g = generalised_force(m.position_m, m.to_vehicle(f));
        let w1: f64 = (0..3).map(|a| f[a] * d[a]).sum();
        let w2: f64 = (0..6).map(|k| g[k] * dq[k]).sum();
        assert!((w1 - w2).abs() < 1e-12);
    }

    /// The stop's force is k_s(|d| − g) sign d outside the window g ± w/2 (w = g/10) and 0
    /// inside the gap, continuous with three continuous derivatives across the window's edges
    /// (finite differences from either side agree), its energy the integral of its force, and
    /// its damping c_s ḋ once fully engaged.
    #[test]
    fn a_stop_is_the_travel_limit_law_smoothed_over_a_tenth_of_its_gap() {
        let (g, ks, cs) = (0.004, 3e6, 500.0);
        let stop = Stop::new(g, ks, cs);
        let w = g / 10.0;
        for d in [0.0, 0.001, -0.0035, 0.00379, -0.00379] {
            assert_eq!(stop.force(d, 1.0), (0.0, 0.0), "{d}");
        }
        for d in [0.00421, 0.005, -0.0061, 0.02] {
            let (push, resist) = stop.force(d, 0.3);
            let exact = ks * (f64::abs(d) - g) * f64::signum(d);
            assert!(
                (push - exact).abs() < 1e-9 * exact.abs(),
                "{d}: {push} vs {exact}"
            );
            assert!((resist - cs * 0.3).abs() < 1e-12, "{d}");
        }
        // The k-th one-sided differences at the edges agree from both sides for k ≤ 3.
        let f = |d: f64| stop.force(d, 0.0).0;
        let h = w * 1e-3;
        for edge in [g - w / 2.0, g + w / 2.0] {
            let left = |k: i32| (f(edge) - f(edge - f64::from(k) * h)) / (f64::from(k) * h);
            let right = |k: i32| (f(edge + f64::from(k) * h) - f(edge)) / (f64::from(k) * h);
            assert!((left(1) - right(1)).abs() < 1e-2 * ks, "slope at {edge}");
            let curv = |s: &dyn Fn(i32) -> f64| (s(2) - s(1)) / h * 2.0;
            assert!(
                (curv(&left) + curv(&right)).abs() < 2e-2 * ks / w,
                "curvature at {edge}"
            );
        }
        // Energy: the midpoint rule of the force from 0.
        for d in [0.0041, 0.0045, -0.007] {
            let n = 200_000;
            let step = d / n as f64;
            let numeric: f64 = (0..n).map(|i| f((i as f64 + 0.5) * step) * step).sum();
            let e = stop.energy(d);
            assert!((numeric - e).abs() < 1e-7 * e, "{d}: {numeric} vs {e}");
        }
        // The same numbers in lanes.
        let lanes: Stop<crate::simd::Lanes<2>> = Mount::side_by_side(&[Mount {
            position_m: [0.0; 3],
            axes: [KelvinLaw {
                c1: 0.0,
                c2: 0.0,
                c3: 0.0,
                k1: 0.0,
                k2: 0.0,
            }; 3],
            rotation: None,
            stops: [Some(stop); 3],
            preload: None,
        }])
        .stops[0]
            .unwrap();
        let d = crate::simd::Lanes::<2>::from_fn(|i| [0.00401, -0.0051][i]);
        let v = crate::simd::Lanes::<2>::from_fn(|i| [0.2, -0.1][i]);
        let (push, resist) = lanes.force(d, v);
        for i in 0..2 {
            assert_eq!(
                (push.lane(i), resist.lane(i)),
                stop.force(d.lane(i), v.lane(i))
            );
        }
    }

    /// About a static deformation the energy is the law's integral less the static force's
    /// work, and the rate there the law's slope.
    #[test]
    fn energy_and_stiffness_about_a_static_deformation() {
        let law = KelvinLaw {
            c1: 1.2e6,
            c2: 2.5e5,
            c3: 6.0e4,
            k1: 0.0,
            k2: 0.0,
        };
        let (ds, d) = (-0.0034, 0.0021);
        let direct = law.elastic_energy(ds + d) - law.elastic_energy(ds) - law.elastic(ds) * d;
        assert!((law.elastic_energy_about(ds, d) - direct).abs() < 1e-12 * direct);
        let h = 1e-7;
        let slope = (law.elastic(ds + h) - law.elastic(ds - h)) / (2.0 * h);
        assert!((law.stiffness_at(ds) - slope).abs() < 1e-6 * slope);
    }

    #[test]
    fn elastic_energy_is_the_integral_of_the_force() {
        let law = KelvinLaw {
            c1: 1.2e6,
            c2: 2.5e5,
            c3: 6.0e4,
            k1: 0.0,
            k2: 0.0,
        };
        let d = 0.004;
        let n = 10_000;
        let h = d / n as f64;
        // Midpoint rule, independent of the closed form.
        let numeric: f64 = (0..n).map(|i| law.elastic((i as f64 + 0.5) * h) * h).sum();
        assert!((numeric - law.elastic_energy(d)).abs() < 1e-9 * numeric);
    }
}
