//! Tests of the metrics stage (`rpms_core::metrics`), one module per file of it.

#[path = "../common/mod.rs"]
mod common;

mod standards;
