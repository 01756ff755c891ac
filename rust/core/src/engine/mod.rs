//! The batch engine: cases times sensor draws in parallel ([`batch`]), each
//! run through the fused per-run pipeline of the kernel (sensors, chain and
//! metrics in a few passes over one buffer, runs side by side in lanes).

pub mod batch;
mod kernel;
