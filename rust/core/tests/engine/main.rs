//! Tests of the engine stage (`rpms_core::engine`), one module per file of it.

#[path = "../common/mod.rs"]
mod common;

mod batch;
