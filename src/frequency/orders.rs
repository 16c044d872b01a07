//! The order sweep of `mountsweep orders` (docs/physics.md §12): for each engine order and each
//! speed of an rpm grid, the linearised powertrain's response to that order's loads — the
//! engine's free inertial force (order 2 of an inline four) and the torque harmonics of the
//! firing — as peak amplitudes: the force each mount passes to the frame, their sum, the
//! powertrain's motion, each mount's dissipated power and the isolation ratios.

use serde::Serialize;

use super::Complex;
use super::response::{Linearised, Response};
use super::solve::Singular;
use crate::physics::engine::INERTIAL_ORDER;
use crate::physics::eom::Powertrain;
use crate::physics::modal;

/// Two orders closer than this are the same order.
const SAME_ORDER: f64 = 1e-9;

/// The most speeds an rpm grid may hold.
const MAX_SPEEDS: usize = 1_000_000;

/// Why an order sweep could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OrdersError {
    /// The rpm grid is not `LO:HI:N` with 0 < LO ≤ HI and N ≥ 1 (N = 1 only for LO = HI).
    #[error("--rpm {given}: {why}; expected LO:HI:N, e.g. --rpm 500:2500:201")]
    Rpm { given: String, why: String },
    /// An order asked for is not positive and finite.
    #[error("--orders: expected orders > 0, got {given}")]
    BadOrder { given: String },
    /// An order asked for is not one the model excites.
    #[error("--orders: the model excites no order {order}; its orders are {available}")]
    NotExcited { order: f64, available: String },
    /// The model excites nothing: no free inertial force and no torque harmonic.
    #[error(
        "the model excites no engine order: give the engine a free force (`engine.enabled`, \
         an inline four) or the torque a pulsation (`torque.firing_amplitude_nm`, \
         `torque.harmonics`)"
    )]
    Nothing,
    /// The dynamic stiffness matrix could not be solved at one point.
    #[error("order {order} at {rpm} rpm: {source}")]
    Singular {
        order: f64,
        rpm: f64,
        source: Singular,
    },
}

/// The engine speeds of a sweep: N speeds evenly from LO to HI (rpm), both included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpmGrid {
    lo: f64,
    hi: f64,
    n: usize,
}

impl RpmGrid {
    /// `LO:HI:N`, checked.
    pub fn parse(text: &str) -> Result<Self, OrdersError> {
        let bad = |why: &str| OrdersError::Rpm {
            given: text.to_string(),
            why: why.to_string(),
        };
        let parts: Vec<&str> = text.split(':').collect();
        let [lo, hi, n] = parts[..] else {
            return Err(bad("expected three parts separated by `:`"));
        };
        let speed = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
        };
        let (Some(lo), Some(hi)) = (speed(lo), speed(hi)) else {
            return Err(bad("LO and HI must be speeds > 0 rpm"));
        };
        let Ok(n) = n.trim().parse::<usize>() else {
            return Err(bad("N must be a whole number of speeds ≥ 1"));
        };
        if hi < lo {
            return Err(bad("HI is below LO"));
        }
        if n == 0 || n > MAX_SPEEDS || (n == 1 && hi != lo) {
            return Err(bad(&format!(
                "N must be from 2 to {MAX_SPEEDS} (1 only when LO = HI)"
            )));
        }
        Ok(Self { lo, hi, n })
    }

    /// The speeds (rpm), ascending.
    pub fn speeds(&self) -> Vec<f64> {
        if self.n == 1 {
            return vec![self.lo];
        }
        let step = (self.hi - self.lo) / (self.n - 1) as f64;
        (0..self.n)
            .map(|i| {
                if i + 1 == self.n {
                    self.hi
                } else {
                    self.lo + step * i as f64
                }
            })
            .collect()
    }

    /// The lowest and highest speed (rpm).
    pub fn range(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }
}

/// What excites an order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The free inertial force of the reciprocating masses (docs/physics.md §3).
    InertialForce,
    /// A harmonic of the torque pulsation about the crank axis (docs/physics.md §12).
    TorqueHarmonic,
}

impl Source {
    /// The source in words.
    pub fn name(self) -> &'static str {
        match self {
            Source::InertialForce => "inertial force",
            Source::TorqueHarmonic => "torque harmonic",
        }
    }
}

/// One order's loads: their generalised forces at a crank speed.
#[derive(Debug, Clone, PartialEq)]
struct OrderLoad {
    order: f64,
    sources: Vec<Source>,
    /// The part of the load that grows as ω² (the inertial force): its generalised force per
    /// unit ω² (N s², N m s²).
    per_omega2: [f64; 6],
    /// The part that does not change with the speed (torque harmonics, N m): complex, its
    /// phase against the crank's.
    constant: [Complex; 6],
}

impl OrderLoad {
    /// The load at crank speed `crank_rad_s` (rad/s).
    fn at(&self, crank_rad_s: f64) -> [Complex; 6] {
        let w2 = crank_rad_s * crank_rad_s;
        std::array::from_fn(|k| self.constant[k] + self.per_omega2[k] * w2)
    }
}

/// Every order the powertrain's engine excites, ascending; loads at one order summed.
fn order_loads(powertrain: &Powertrain) -> Vec<OrderLoad> {
    let mut loads: Vec<OrderLoad> = Vec::new();
    if let Some(engine) = &powertrain.engine {
        let i = slot(&mut loads, INERTIAL_ORDER);
        // F_in = 4 m_r r λ ω² cos 2φ: amplitude mass_factor·ω², phase 0 against the crank.
        let load = &mut loads[i];
        load.sources.push(Source::InertialForce);
        load.per_omega2 = engine.unit_generalised.map(|g| g * engine.mass_factor);
    }
    if let Some(firing) = &powertrain.firing {
        for h in &firing.harmonics {
            let i = slot(&mut loads, h.order);
            let load = &mut loads[i];
            if !load.sources.contains(&Source::TorqueHarmonic) {
                load.sources.push(Source::TorqueHarmonic);
            }
            // T cos(kφ + φ_k) on the roll coordinate, where the drive torque acts.
            load.constant[3] += Complex::from_polar(h.amplitude_nm, h.phase_rad);
        }
    }
    loads.sort_by(|a, b| a.order.total_cmp(&b.order));
    loads
}

/// The index of `order`'s load in `loads`, a new empty one when it has none yet.
fn slot(loads: &mut Vec<OrderLoad>, order: f64) -> usize {
    if let Some(i) = loads
        .iter()
        .position(|l| (l.order - order).abs() < SAME_ORDER)
    {
        return i;
    }
    loads.push(OrderLoad {
        order,
        sources: Vec::new(),
        per_omega2: [0.0; 6],
        constant: [Complex::new(0.0, 0.0); 6],
    });
    loads.len() - 1
}

/// What to sweep: the speeds and, optionally, which of the excited orders.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderRequest {
    pub rpm: RpmGrid,
    /// The orders to report (default: every order the engine excites).
    pub orders: Option<Vec<f64>>,
}

/// An order sweep (docs/schema.md, `orders --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderReport {
    /// How amplitudes are given: always "peak" (RMS = peak/√2).
    pub amplitudes: &'static str,
    /// The loads solved for: the engine's (the frame stands still).
    pub inputs: &'static str,
    /// The undamped natural frequencies of the linearised powertrain (Hz, ascending).
    pub natural_frequencies_hz: [f64; 6],
    pub orders: Vec<OrderCurve>,
    /// What the linearisation leaves out of this model, in words.
    pub notes: Vec<String>,
}

/// One order against speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderCurve {
    /// The order: multiples of the crank's turning frequency n/60.
    pub order: f64,
    /// What excites it.
    pub sources: Vec<Source>,
    /// The speeds of the sweep's range where the order meets a natural frequency.
    pub resonances: Vec<Resonance>,
    pub points: Vec<OrderPoint>,
}

/// Where an order's frequency order·n/60 equals a natural frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Resonance {
    /// The mode, 1–6 in ascending frequency.
    pub mode: usize,
    /// Its natural frequency (Hz).
    pub natural_hz: f64,
    /// The engine speed (rpm): 60 f_n / order.
    pub rpm: f64,
}

/// One order at one speed: peak amplitudes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderPoint {
    /// Engine speed (rpm).
    pub rpm: f64,
    /// The order's frequency order·n/60 (Hz).
    pub frequency_hz: f64,
    /// The powertrain's translation amplitudes x, y, z (m).
    pub translation_m: [f64; 3],
    /// Its rotation amplitudes roll, pitch, yaw (rad).
    pub rotation_rad: [f64; 3],
    /// The force amplitude each mount passes to the frame, mounts 1–4, vehicle axes x, y, z (N).
    pub mount_force_n: [[f64; 3]; 4],
    /// The amplitude of the mounts' summed force on the frame, per axis x, y, z (N).
    pub frame_force_n: [f64; 3],
    /// √(Σ_axes |F̂ⱼ|²) of the summed force (N): the line of the plot.
    pub frame_force_total_n: f64,
    /// The amplitude of the mounts' summed moment about C on the frame, x, y, z (N m).
    pub frame_moment_nm: [f64; 3],
    /// Each mount's mean dissipated power ½ ω Im K* |D̂|², summed over its axes (W).
    pub mount_power_w: [f64; 4],
    /// The four mounts' together (W).
    pub power_w: f64,
    /// |F̂ transmitted| / |F̂ applied| over the three force components: 1 for a rigidly
    /// mounted engine; `null` when the order applies no force.
    pub force_isolation: Option<f64>,
    /// The same for the moments about C; `null` when the order applies no moment.
    pub moment_isolation: Option<f64>,
}

/// √(Σ |zₖ|²) of some complex amplitudes.
fn norm(z: &[Complex]) -> f64 {
    z.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

impl OrderPoint {
    /// The point of `response` to `load` at `rpm` and `frequency_hz`.
    fn of(rpm: f64, frequency_hz: f64, load: &[Complex; 6], r: &Response) -> Self {
        let abs3 = |z: &[Complex]| [z[0].norm(), z[1].norm(), z[2].norm()];
        let mount_power_w = r.power_w.map(|axes| axes.iter().sum());
        let ratio = |transmitted: &[Complex], applied: &[Complex]| {
            let a = norm(applied);
            (a > 0.0).then(|| norm(transmitted) / a)
        };
        Self {
            rpm,
            frequency_hz,
            translation_m: abs3(&r.displacement[..3]),
            rotation_rad: abs3(&r.displacement[3..]),
            mount_force_n: r.force_n.map(|f| abs3(&f)),
            frame_force_n: abs3(&r.frame_wrench[..3]),
            frame_force_total_n: norm(&r.frame_wrench[..3]),
            frame_moment_nm: abs3(&r.frame_wrench[3..]),
            mount_power_w,
            power_w: mount_power_w.iter().sum(),
            force_isolation: ratio(&r.frame_wrench[..3], &load[..3]),
            moment_isolation: ratio(&r.frame_wrench[3..], &load[3..]),
        }
    }
}

/// The order sweep of `powertrain` (linearised about q = 0) on Kelvin mounts over `request`.
pub fn sweep(powertrain: &Powertrain, request: &OrderRequest) -> Result<OrderReport, OrdersError> {
    sweep_linearised(powertrain, &Linearised::of(powertrain), request)
}

/// The order sweep of `powertrain` over `request`, its mounts as `linear` has them.
pub fn sweep_linearised(
    powertrain: &Powertrain,
    linear: &Linearised,
    request: &OrderRequest,
) -> Result<OrderReport, OrdersError> {
    let loads = chosen(order_loads(powertrain), request.orders.as_deref())?;
    let natural_frequencies_hz = modal::modes(powertrain).frequencies_hz;
    let speeds = request.rpm.speeds();
    let (lo, hi) = request.rpm.range();
    let mut orders = Vec::with_capacity(loads.len());
    for load in loads {
        let mut points = Vec::with_capacity(speeds.len());
        for &rpm in &speeds {
            let crank = 2.0 * std::f64::consts::PI * rpm / 60.0;
            let omega = load.order * crank;
            let f = load.at(crank);
            let r = linear
                .respond(omega, &f)
                .map_err(|source| OrdersError::Singular {
                    order: load.order,
                    rpm,
                    source,
                })?;
            points.push(OrderPoint::of(
                rpm,
                omega / (2.0 * std::f64::consts::PI),
                &f,
                &r,
            ));
        }
        let resonances = natural_frequencies_hz
            .iter()
            .enumerate()
            .map(|(m, &f)| Resonance {
                mode: m + 1,
                natural_hz: f,
                rpm: 60.0 * f / load.order,
            })
            .filter(|r| r.natural_hz > 0.0 && r.rpm >= lo && r.rpm <= hi)
            .collect();
        orders.push(OrderCurve {
            order: load.order,
            sources: load.sources,
            resonances,
            points,
        });
    }
    Ok(OrderReport {
        amplitudes: "peak",
        inputs: "engine",
        natural_frequencies_hz,
        orders,
        notes: Vec::new(),
    })
}

/// The loads of the orders `wanted` (every one when `None`), in the order asked.
fn chosen(loads: Vec<OrderLoad>, wanted: Option<&[f64]>) -> Result<Vec<OrderLoad>, OrdersError> {
    if loads.is_empty() {
        return Err(OrdersError::Nothing);
    }
    let Some(wanted) = wanted else {
        return Ok(loads);
    };
    let available = loads
        .iter()
        .map(|l| crate::format::short(l.order, 6))
        .collect::<Vec<_>>()
        .join(", ");
    let mut out = Vec::with_capacity(wanted.len());
    for &order in wanted {
        if !(order.is_finite() && order > 0.0) {
            return Err(OrdersError::BadOrder {
                given: order.to_string(),
            });
        }
        match loads.iter().find(|l| (l.order - order).abs() < SAME_ORDER) {
            Some(l) if !out.iter().any(|o: &OrderLoad| o.order == l.order) => out.push(l.clone()),
            Some(_) => {}
            None => {
                return Err(OrdersError::NotExcited {
                    order,
                    available: available.clone(),
                });
            }
        }
    }
    Ok(out)
}

impl OrderReport {
    /// The sweep as CSV: a header, then one row per order and speed (docs/schema.md).
    pub fn csv(&self) -> String {
        let mut header: Vec<String> = ["order", "rpm", "frequency_hz"].map(String::from).to_vec();
        header.extend(["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"].map(String::from));
        for m in 1..=4 {
            for a in ["x", "y", "z"] {
                header.push(format!("mount{m}_force_{a}_n"));
            }
        }
        for a in ["x", "y", "z"] {
            header.push(format!("frame_force_{a}_n"));
        }
        header.push("frame_force_total_n".into());
        for a in ["x", "y", "z"] {
            header.push(format!("frame_moment_{a}_nm"));
        }
        for m in 1..=4 {
            header.push(format!("mount{m}_power_w"));
        }
        header.extend(["power_w", "force_isolation", "moment_isolation"].map(String::from));
        let mut out = header.join(",");
        out.push('\n');
        for curve in &self.orders {
            for p in &curve.points {
                let mut row = vec![curve.order, p.rpm, p.frequency_hz];
                row.extend(p.translation_m);
                row.extend(p.rotation_rad);
                row.extend(p.mount_force_n.iter().flatten());
                row.extend(p.frame_force_n);
                row.push(p.frame_force_total_n);
                row.extend(p.frame_moment_nm);
                row.extend(p.mount_power_w);
                row.push(p.power_w);
                let mut cells: Vec<String> = row.iter().map(|x| x.to_string()).collect();
                for ratio in [p.force_isolation, p.moment_isolation] {
                    cells.push(ratio.map(|x| x.to_string()).unwrap_or_default());
                }
                out.push_str(&cells.join(","));
                out.push('\n');
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpm_grids_are_checked_and_include_both_ends() {
        let g = RpmGrid::parse("500:2500:5").unwrap();
        assert_eq!(g.speeds(), vec![500.0, 1000.0, 1500.0, 2000.0, 2500.0]);
        assert_eq!(RpmGrid::parse("800:800:1").unwrap().speeds(), vec![800.0]);
        for bad in [
            "500:2500",
            "0:100:3",
            "900:800:3",
            "500:900:1",
            "500:900:x",
            "a:900:3",
        ] {
            let e = RpmGrid::parse(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--rpm {bad}: ")), "{e}");
        }
    }
}
