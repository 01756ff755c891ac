//! Tests of the vehicle stage (`rpms_core::vehicle`), one module per file of it.

#[path = "../common/mod.rs"]
mod common;

mod fullcar;
mod integrate;
mod models;
