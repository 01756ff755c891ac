//! Tests of the protocols stage (`rpms_core::protocols`), one module per file of it.

#[path = "../common/mod.rs"]
mod common;

mod calibration;
mod certify;
