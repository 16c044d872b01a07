//! The frequency domain (docs/physics.md §12): the powertrain linearised about its rest position,
//! each mount's complex stiffness K*(ω) along its own axes ([`stiffness`]), the dynamic
//! stiffness Z(ω) = −ω²M + Σᵢ Jᵢᵀ Rᵢ diag(K*ᵢ(ω)) Rᵢᵀ Jᵢ and its solution for harmonic loads
//! ([`response`], [`solve`]), and the order sweep of `mountsweep orders` ([`orders`]).
//!
//! Amplitudes are complex and **peak**: a quantity x(t) = Re(X̂ e^{iωt}) has the amplitude |X̂|
//! (its RMS is |X̂|/√2). The physics here takes the physics' parameter structs, never the model.

pub mod orders;
pub mod response;
pub mod solve;
pub mod stiffness;

/// The complex numbers of this module (the FFT crate's, already a dependency).
pub use realfft::num_complex::Complex64 as Complex;
