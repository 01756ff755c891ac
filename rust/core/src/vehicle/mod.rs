//! Stage 1, the vehicle: models behind the [`model::VehicleModel`] trait
//! (half, quarter and full car), the fixed-step integrators and whole runs
//! over a road (docs/model.md, sections 2 to 5).

pub mod fullcar;
pub mod halfcar;
pub mod integrate;
pub mod model;
pub mod quartercar;
pub mod simulate;
