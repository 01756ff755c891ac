//! Tests of the sensors stage (`rpms_core::sensors`), one module per file of it.

#[path = "../common/mod.rs"]
mod common;

mod acquire;
mod reading;
mod terms;
