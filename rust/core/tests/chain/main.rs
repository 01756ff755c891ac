//! Tests of the chain stage (`rpms_core::chain`), one module per file of it.

#[path = "../common/mod.rs"]
mod common;

mod measure;
mod robust;
