//! The observers of a job: statistics of the heat flux P(tₙ) (the paper's Table 5), mount
//! deformation and transmitted force (docs/physics.md §6), and thinned curves for pictures (the
//! time-series trace is [`super::trace`]'s).

use crate::simd::Real;
use crate::step::{Observer, Sample};

/// Min, max, mean and RMS of the heat flux over the samples P(tₙ), n = 0 … N−1 (W), of one
/// job or of several side by side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluxStats<V = f64> {
    pub min_w: V,
    pub max_w: V,
    sum: V,
    sum_sq: V,
    count: u64,
}

impl<V: Real> Default for FluxStats<V> {
    fn default() -> Self {
        Self {
            min_w: V::splat(f64::INFINITY),
            max_w: V::splat(f64::NEG_INFINITY),
            sum: V::splat(0.0),
            sum_sq: V::splat(0.0),
            count: 0,
        }
    }
}

impl<V: Real> FluxStats<V> {
    /// Lane `i`'s statistics.
    pub fn lane(&self, i: usize) -> FluxStats {
        FluxStats {
            min_w: self.min_w.lane(i),
            max_w: self.max_w.lane(i),
            sum: self.sum.lane(i),
            sum_sq: self.sum_sq.lane(i),
            count: self.count,
        }
    }
}

impl FluxStats {
    pub fn mean_w(&self) -> f64 {
        self.sum / self.count as f64
    }

    pub fn rms_w(&self) -> f64 {
        (self.sum_sq / self.count as f64).sqrt()
    }

    pub fn count(&self) -> u64 {
        self.count
    }
}

impl<V: Real> Observer<V> for FluxStats<V> {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, V>) {
        let p = s.rates.power_w;
        self.min_w = self.min_w.min(p);
        self.max_w = self.max_w.max(p);
        self.sum += p;
        self.sum_sq = p.mul_add(p, self.sum_sq);
        self.count += 1;
    }
}

/// Peak and mean-square deformation of each mount axis, and the mean square of the total
/// force the frame receives along each axis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotionStats<V = f64> {
    peak_m: [[V; 3]; 4],
    sum_sq_m2: [[V; 3]; 4],
    force_sum_sq_n2: [V; 3],
    count: u64,
    /// The vertical velocities ż₀ of the frame and ż of the powertrain at C at the last
    /// sample, and that sample's time (s).
    last_velocity: [V; 2],
    last_t_s: f64,
    /// Σ of the squared vertical accelerations of frame and powertrain between samples.
    accel_sum_sq: [V; 2],
}

impl<V: Real> MotionStats<V> {
    /// Lane `i`'s statistics.
    pub fn lane(&self, i: usize) -> MotionStats {
        MotionStats {
            peak_m: self.peak_m.map(|m| m.map(|x| x.lane(i))),
            sum_sq_m2: self.sum_sq_m2.map(|m| m.map(|x| x.lane(i))),
            force_sum_sq_n2: self.force_sum_sq_n2.map(|x| x.lane(i)),
            count: self.count,
            last_velocity: self.last_velocity.map(|x| x.lane(i)),
            last_t_s: self.last_t_s,
            accel_sum_sq: self.accel_sum_sq.map(|x| x.lane(i)),
        }
    }
}

impl MotionStats {
    /// Largest |dᵢⱼ| over mounts and samples, per axis x, y, z (m).
    pub fn deformation_peak_m(&self) -> [f64; 3] {
        [0, 1, 2].map(|j| self.peak_m.iter().fold(0.0f64, |m, p| m.max(p[j])))
    }

    /// RMS of dᵢⱼ over samples, the largest over mounts, per axis (m).
    pub fn deformation_rms_m(&self) -> [f64; 3] {
        let n = self.count as f64;
        [0, 1, 2].map(|j| {
            self.sum_sq_m2
                .iter()
                .fold(0.0f64, |m, s| m.max((s[j] / n).sqrt()))
        })
    }

    /// RMS of Σᵢ fᵢⱼ, the total force transmitted to the frame along each axis (N).
    pub fn force_rms_n(&self) -> [f64; 3] {
        let n = self.count as f64;
        self.force_sum_sq_n2.map(|s| (s / n).sqrt())
    }

    /// RMS of the vertical acceleration at C of the frame (z̈₀) and of the powertrain (z̈)
    /// (m/s²), taking for each sample the change of the velocity to the next sample over the
    /// time between them.
    pub fn accel_rms_m_s2(&self) -> [f64; 2] {
        let n = self.count.saturating_sub(1) as f64;
        self.accel_sum_sq.map(|s| (s / n).sqrt())
    }
}

impl<V: Real> Observer<V> for MotionStats<V> {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, V>) {
        let d = &s.rates.deformation_m;
        let f = &s.rates.force_n;
        for i in 0..4 {
            for j in 0..3 {
                self.peak_m[i][j] = self.peak_m[i][j].max(d[i][j].abs());
                self.sum_sq_m2[i][j] = d[i][j].mul_add(d[i][j], self.sum_sq_m2[i][j]);
            }
        }
        for j in 0..3 {
            let total = f[0][j] + f[1][j] + f[2][j] + f[3][j];
            self.force_sum_sq_n2[j] = total.mul_add(total, self.force_sum_sq_n2[j]);
        }
        let velocity = [s.frame.qd0[2], s.qd[2]];
        if self.count > 0 {
            let per_s = 1.0 / (s.t_s - self.last_t_s);
            for (k, v) in velocity.into_iter().enumerate() {
                let a = (v - self.last_velocity[k]) * per_s;
                self.accel_sum_sq[k] = a.mul_add(a, self.accel_sum_sq[k]);
            }
        }
        self.last_velocity = velocity;
        self.last_t_s = s.t_s;
        self.count += 1;
    }
}

/// How often and how hard each mount's stops were hit (docs/physics.md §13): the samples at
/// which a stop pushed, and the largest stop force, per mount with stops.
#[derive(Debug, Clone, PartialEq)]
pub struct SnubStats<V = f64> {
    /// Which mounts have stops.
    mounts: [bool; 4],
    /// Per lane, per mount: the samples in contact.
    contacts: Vec<[u64; 4]>,
    /// The largest stop force over the samples, per mount (N).
    peak_n: [V; 4],
    count: u64,
}

impl<V: Real> SnubStats<V> {
    /// Statistics of the mounts marked in `mounts`, for `V::LANES` lanes.
    pub fn new(mounts: [bool; 4]) -> Self {
        Self {
            mounts,
            contacts: vec![[0; 4]; V::LANES],
            peak_n: [V::splat(0.0); 4],
            count: 0,
        }
    }

    /// Lane `i`'s statistics.
    pub fn lane(&self, i: usize) -> SnubStats {
        SnubStats {
            mounts: self.mounts,
            contacts: vec![self.contacts[i]],
            peak_n: self.peak_n.map(|x| x.lane(i)),
            count: self.count,
        }
    }
}

impl SnubStats {
    /// Per mount: the share of the samples in contact with a stop, `None` for a mount
    /// without stops.
    pub fn time_frac(&self) -> [Option<f64>; 4] {
        let n = self.count as f64;
        [0, 1, 2, 3].map(|i| self.mounts[i].then(|| self.contacts[0][i] as f64 / n))
    }

    /// Per mount: the largest stop force over the samples (N), `None` without stops.
    pub fn force_peak_n(&self) -> [Option<f64>; 4] {
        [0, 1, 2, 3].map(|i| self.mounts[i].then_some(self.peak_n[i]))
    }
}

impl<V: Real> Observer<V> for SnubStats<V> {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, V>) {
        let f = &s.rates.stop_force_n;
        for i in (0..4).filter(|&i| self.mounts[i]) {
            self.peak_n[i] = self.peak_n[i].max(f[i]);
            for (lane, c) in self.contacts.iter_mut().enumerate() {
                c[i] += u64::from(f[i].lane(lane) > 0.0);
            }
        }
        self.count += 1;
    }
}

/// Thinned curves for pictures: time, the heat of each mount so far, and the heat flux, at
/// about `points` instants spread over the run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curves {
    every: u64,
    pub t_s: Vec<f64>,
    /// Cumulative dissipated heat of mounts 1–4 (J).
    pub heat_by_mount_j: Vec<[f64; 4]>,
    /// Heat flux P(tₙ) (W).
    pub flux_w: Vec<f64>,
}

impl Curves {
    pub fn new(steps: u64, points: u64) -> Self {
        Self {
            every: (steps / points.max(1)).max(1),
            ..Self::default()
        }
    }
}

impl Curves {
    /// Takes lane `lane`'s sample when its step is one to keep.
    #[inline(always)]
    pub fn observe_lane<V: Real>(&mut self, s: &Sample<'_, V>, lane: usize) {
        if !s.n.is_multiple_of(self.every) {
            return;
        }
        self.t_s.push(s.t_s);
        self.heat_by_mount_j.push(s.ledger.lane(lane).by_mount_j());
        self.flux_w.push(s.rates.power_w.lane(lane));
    }
}
