//! The physics (docs/physics.md §1–4): mount kinematics and forces, the engine's loads, the frame's
//! motion, the equations of motion they make together, and the mounts' temperatures.

pub mod engine;
pub mod eom;
pub mod excitation;
pub mod frame;
pub mod kinds;
pub mod measured;
pub mod modal;
pub mod mounts;
pub mod random;
pub mod road;
pub mod statics;
pub mod synthesis;
pub mod thermal;
pub mod vehicle;

/// Names of the six generalised coordinates, in order (docs/physics.md §1).
pub const COORDINATES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Names of the three mount axes.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// Names of the six frame channels, in order (docs/schema.md).
pub const FRAME_CHANNELS: [&str; 6] = ["x0", "y0", "z0", "roll0", "pitch0", "yaw0"];
