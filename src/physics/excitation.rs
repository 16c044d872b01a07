//! The chassis frame's motion q₀(t), q̇₀(t) (MODEL.md §3) and the job's random stream.
//!
//! Random numbers come from one ChaCha8 stream per job, drawn in a fixed order: at the first
//! step of every frame sample interval, the six frame channels x0 y0 z0 roll0 pitch0 yaw0 of
//! the sample that ends the interval (kind `uniform` only); then, every step, the torque's U.
//! The torque's U is drawn even when the torque is off, so that switching the torque leaves
//! the frame's excitation the same. A draw is U = (next_u64 >> 11) · 2⁻⁵³, uniform on [0, 1).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// How the frame moves, checked and ready to sample.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameMotion {
    /// Paper eq 31: every `steps_per_sample` steps a new sample uₖ = Aₖ (U − 0.5) per
    /// channel, linearly interpolated; the frame starts at 0 **(decision)**, like the
    /// powertrain, so that A − A_d is the elastic energy stored.
    Uniform {
        /// Peak-to-peak Aₖ per channel (m, rad).
        amplitudes: [f64; 6],
        /// Sample interval Δtₑ in integration steps (≥ 1).
        steps_per_sample: u64,
    },
    /// q₀ₖ = Aₖ sin(2π fₖ t + φₖ).
    Sine {
        amplitudes: [f64; 6],
        frequencies_hz: [f64; 6],
        phases_rad: [f64; 6],
    },
    /// The frame is still.
    None,
}

/// The frame's position (m, rad) and velocity (m/s, rad/s) at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameState {
    pub q0: [f64; 6],
    pub qd0: [f64; 6],
}

/// The job's random stream (see the module docs for the order of draws).
#[derive(Debug, Clone)]
pub struct RandomStream(ChaCha8Rng);

impl RandomStream {
    pub fn new(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }

    /// U uniform on [0, 1) with 53 random bits.
    #[inline(always)]
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The frame motion as a job samples it, step by step.
///
/// For `uniform`, it holds the two samples bounding the current interval; [`Frame::begin_step`]
/// must be called once per step, in order, before the stage evaluations of that step.
#[derive(Debug, Clone)]
pub struct Frame {
    motion: FrameMotion,
    start: [f64; 6],
    slope: [f64; 6],
    /// Position of the step's start within the interval, and the step's length, as fractions
    /// of the interval.
    offset: f64,
    width: f64,
    interval_s: f64,
    end: [f64; 6],
}

impl Frame {
    /// `dt_s` is the integration step.
    pub fn new(motion: FrameMotion, dt_s: f64) -> Self {
        let interval_s = match &motion {
            FrameMotion::Uniform {
                steps_per_sample, ..
            } => *steps_per_sample as f64 * dt_s,
            _ => dt_s,
        };
        Self {
            motion,
            start: [0.0; 6],
            slope: [0.0; 6],
            offset: 0.0,
            width: 1.0,
            interval_s,
            end: [0.0; 6],
        }
    }

    /// Prepares step `n`, drawing a new sample from `rng` when an interval starts.
    #[inline(always)]
    pub fn begin_step(&mut self, n: u64, rng: &mut RandomStream) {
        if let FrameMotion::Uniform {
            amplitudes,
            steps_per_sample,
        } = &self.motion
        {
            let within = n % steps_per_sample;
            if within == 0 {
                self.start = self.end;
                for k in 0..6 {
                    self.end[k] = amplitudes[k] * (rng.uniform() - 0.5);
                }
                let inv = 1.0 / self.interval_s;
                for k in 0..6 {
                    self.slope[k] = (self.end[k] - self.start[k]) * inv;
                }
            }
            let per = *steps_per_sample as f64;
            self.offset = within as f64 / per;
            self.width = 1.0 / per;
        }
    }

    /// The frame at stage time `t_s`, a fraction `stage` ∈ {0, ½, 1} through the current step.
    #[inline(always)]
    pub fn at(&self, t_s: f64, stage: f64, out: &mut FrameState) {
        match &self.motion {
            FrameMotion::Uniform { .. } => {
                let frac = self.offset + stage * self.width;
                for k in 0..6 {
                    out.q0[k] = self.start[k] + (self.end[k] - self.start[k]) * frac;
                    out.qd0[k] = self.slope[k];
                }
            }
            FrameMotion::Sine {
                amplitudes,
                frequencies_hz,
                phases_rad,
            } => {
                for k in 0..6 {
                    if amplitudes[k] == 0.0 {
                        out.q0[k] = 0.0;
                        out.qd0[k] = 0.0;
                        continue;
                    }
                    let w = 2.0 * std::f64::consts::PI * frequencies_hz[k];
                    let (s, c) = (w * t_s + phases_rad[k]).sin_cos();
                    out.q0[k] = amplitudes[k] * s;
                    out.qd0[k] = amplitudes[k] * w * c;
                }
            }
            FrameMotion::None => *out = FrameState::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_interpolates_linearly_between_samples() {
        let motion = FrameMotion::Uniform {
            amplitudes: [1.0; 6],
            steps_per_sample: 2,
        };
        let mut frame = Frame::new(motion, 0.5);
        let mut rng = RandomStream::new(7);
        let mut reference = RandomStream::new(7);
        let first: Vec<f64> = (0..6).map(|_| reference.uniform() - 0.5).collect();
        let mut s = FrameState::default();
        frame.begin_step(0, &mut rng);
        frame.at(0.0, 0.0, &mut s);
        assert_eq!(s.q0, [0.0; 6], "the frame starts at rest position");
        frame.at(0.5, 1.0, &mut s);
        // Halfway through a 1 s interval after one 0.5 s step.
        for k in 0..6 {
            assert!((s.q0[k] - first[k] / 2.0).abs() < 1e-15);
            assert!((s.qd0[k] - first[k]).abs() < 1e-15);
        }
        frame.begin_step(1, &mut rng);
        frame.at(1.0, 1.0, &mut s);
        for k in 0..6 {
            assert!((s.q0[k] - first[k]).abs() < 1e-15);
        }
    }

    #[test]
    fn uniform_draws_cover_the_unit_interval() {
        let mut rng = RandomStream::new(1);
        let draws: Vec<f64> = (0..100_000).map(|_| rng.uniform()).collect();
        assert!(draws.iter().all(|&u| (0.0..1.0).contains(&u)));
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        // Standard error of the mean of U(0,1) over 1e5 draws: 0.289/316 ≈ 9e-4.
        assert!((mean - 0.5).abs() < 4e-3, "{mean}");
    }
}
