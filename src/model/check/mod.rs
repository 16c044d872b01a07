//! Validation: a [`ModelFile`] becomes a [`Model`] only when every number in it makes sense.
//! Each problem is reported against its dotted key, all of them at once. One file per table of
//! a model file; this one holds the [`Checker`] they share and the order they run in.

mod band;
mod body;
mod coupling;
mod engine;
mod frame;
mod kinds;
mod mounts;
mod plausible;
mod psd;
mod road;
mod signal;
mod solver;
mod spectral;
mod statics;
mod thermal;
mod vehicle;

#[cfg(test)]
mod testing;

pub use signal::SignalCache;

use super::Model;
use super::file::ModelFile;
use crate::physics::excitation::FrameMotion;

impl ModelFile {
    /// Validates every number and resolves the overrides: the only way to a [`Model`].
    pub fn check(&self) -> Result<Model, Vec<(String, String)>> {
        self.check_with(&SignalCache::default())
    }

    /// [`check`](Self::check), taking a measured signal's grid from `signals` when an earlier
    /// model made it.
    pub fn check_with(&self, signals: &SignalCache) -> Result<Model, Vec<(String, String)>> {
        let mut c = Checker::default();
        let mut warnings = Vec::new();

        let (mass_kg, inertia_kg_m2) = body::check_body(&mut c, &self.body);
        let mounts = mounts::check_mounts(&mut c, &self.mounts);
        let elements = kinds::check_kinds(&mut c, &self.mounts, &mounts);
        // The run-up spans the run as given, before the solver's numbers are checked.
        let given_duration_s = self.solver.dt * self.solver.steps as f64;
        let engine = engine::check_engine(&mut c, &self.engine, given_duration_s);
        let torque = engine::check_torque(&mut c, &self.torque);
        let firing = engine::check_firing(&mut c, &self.engine, &self.torque, given_duration_s);
        let crank_axis = engine::check_crank_axis(&mut c, &self.engine);
        let solver::Solver {
            dt_s,
            steps,
            divergence_limit_m,
        } = solver::check_solver(&mut c, &self.solver);

        let duration_s = dt_s * self.solver.steps as f64;
        let frame = frame::check_frame(
            &mut c,
            &self.excitation.frame,
            &self.body,
            frame::Run {
                signals,
                dt_s,
                duration_s,
            },
            &mut warnings,
        );
        let (nperseg, band_hz) = spectral::check_spectral(
            &mut c,
            &self.spectral,
            spectral::Inputs {
                frame: &frame,
                engine: engine.as_ref(),
                dt_s,
                steps,
                duration_s,
            },
        );
        let thermal = self
            .thermal
            .as_ref()
            .map(|th| thermal::check_thermal(&mut c, th, dt_s));

        if c.problems.is_empty()
            && let FrameMotion::Vehicle { vehicle, .. } = &frame
        {
            vehicle::check_truck_modes(
                &mut c,
                vehicle,
                vehicle::Powertrain {
                    mass_kg,
                    inertia_kg_m2: &inertia_kg_m2,
                    mounts: &mounts,
                },
                dt_s,
                &mut warnings,
            );
        }
        // The static position needs every number it is solved from.
        let (mounts, position, held_torque_nm) = if c.problems.is_empty() {
            let body = statics::Body {
                mass_kg,
                mounts: &mounts,
                torque: torque.as_ref(),
                crank_axis,
                travel_m: divergence_limit_m,
            };
            statics::resting(&mut c, self.statics.as_ref(), body)
        } else {
            (mounts, None, None)
        };
        if !c.problems.is_empty() {
            return Err(c.problems);
        }
        Ok(Model {
            mass_kg,
            inertia_kg_m2,
            mounts,
            elements,
            statics: position,
            held_torque_nm,
            engine,
            torque,
            firing,
            crank_axis,
            frame,
            dt_s,
            steps,
            divergence_limit_m,
            nperseg,
            band_hz,
            thermal,
            warnings,
            implausible: c.implausible,
        })
    }
}

/// Collects problems as (key, message) while the model is built, and the implausible values.
#[derive(Default)]
struct Checker {
    problems: Vec<(String, String)>,
    implausible: Vec<(String, String)>,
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
