//! The built-in models: the paper's truck on classic (rubber–metal) and hydraulic mounts
//! (docs/physics.md §2, the paper's Tables 1–4, and the defaults the paper does not give), and
//! the same truck on mounts of the kinds of docs/physics.md §11 as a mount engineer knows them.

use super::file::{Coefficients, HydraulicFile, KindName, ModelFile, MountsFile};

/// The preset names, in the order they are listed to users.
pub const PRESETS: [&str; 4] = [
    "paper-classic",
    "paper-hydraulic",
    "truck-rubber",
    "truck-hydraulic",
];

/// The preset called `name`, if there is one.
pub fn preset(name: &str) -> Option<ModelFile> {
    match name {
        // The defaults of every model-file table are the classic mounts.
        "paper-classic" => Some(ModelFile::default()),
        // Same stiffness (Table 3), a hundred times the damping (Table 4).
        "paper-hydraulic" => Some(ModelFile {
            mounts: MountsFile {
                k1: 62_000.0,
                k2: 100.0,
                ..MountsFile::default()
            },
            ..ModelFile::default()
        }),
        "truck-rubber" => Some(truck_rubber()),
        "truck-hydraulic" => Some(truck_hydraulic()),
        _ => None,
    }
}

/// Filled rubber: a loss factor of 0.1 nearly flat over 2–100 Hz (filled natural rubber has
/// 0.05–0.15) from Maxwell branches, no Kelvin damping; compression rate the paper's c₁ along
/// z, the shear rate along x and y a third of it (illustrative, in the quarter-to-a-third range
/// of bonded rubber mounts); c₂, c₃ the paper's (Table 3).
fn truck_rubber() -> ModelFile {
    let shear = Coefficients {
        c1: Some(4.0e5),
        ..Coefficients::default()
    };
    ModelFile {
        mounts: MountsFile {
            kind: Some(KindName::Maxwell),
            k1: 0.0,
            k2: 0.0,
            loss_factor: Some(0.1),
            band_hz: Some(vec![2.0, 100.0]),
            x: Some(shear.clone()),
            y: Some(shear),
            ..MountsFile::default()
        },
        ..ModelFile::default()
    }
}

/// A hydraulic mount with inertia track and decoupler along z on the paper's classic rubber
/// (Tables 3–4): every fluid value illustrative, chosen for what such a mount's datasheet shows
/// (Christopherson & Jazar 2006, Kim & Singh): a loss-angle peak of 45° at 9.8 Hz at 2 mm, |K*|
/// about twice the static rate at 43 Hz, the decoupler taking the flow of amplitudes below 0.1 mm
/// (its gap volume g_d A_d = 5e-7 m³ is A_p × 0.1 mm).
fn truck_hydraulic() -> ModelFile {
    let piston_area = 5e-3;
    // C₁ = A_p²/c₁: the fluid's rate equals the rubber's, K(∞) = 2c₁.
    let upper = piston_area * piston_area / 1.2e6;
    ModelFile {
        mounts: MountsFile {
            kind: Some(KindName::Hydraulic),
            hydraulic: Some(HydraulicFile {
                piston_area_m2: Some(piston_area),
                upper_compliance_m5_n: Some(upper),
                lower_compliance_m5_n: Some(2e-9),
                // With C₁, C₂: the track resonance √((C₁+C₂)/(I_t C₁ C₂)) at 12.4 Hz.
                track_inertia_kg_m4: Some(7.96e6),
                // Sets the loss-angle peak: 45° at 2 mm (48° with the decoupler locked).
                track_resistance_n_s_m5: Some(4.2e8),
                track_resistance_quadratic_n_s2_m8: Some(0.0),
                decoupler_gap_m: Some(5e-4),
                decoupler_area_m2: Some(1e-3),
                // The plate against C₁ resonates at 350 Hz, above the orders.
                decoupler_inertia_kg_m4: Some(1e4),
                // ζ = 0.2 at that resonance.
                decoupler_resistance_n_s_m5: Some(8.8e6),
                // A hundred times the upper chamber's stiffness 1/C₁.
                decoupler_stop_stiffness_n_m5: Some(100.0 / upper),
            }),
            ..MountsFile::default()
        },
        ..ModelFile::default()
    }
}
