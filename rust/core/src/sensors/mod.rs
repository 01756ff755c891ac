//! Stage 2, the sensors: what a body-mounted accelerometer, laser and
//! encoder see ([`truth`]), the concrete sensors of one run and the table
//! of their terms ([`terms`]), how a study draws them ([`draw`]) and what
//! they read: the paper model's triggered samples ([`reading`]) or the clocked
//! time-domain acquisition ([`acquire`]) with its noise ([`normal`]), bias
//! process ([`bias`]) and road macrotexture ([`texture`]) (docs/model.md,
//! section 6).
//!
//! Each error term is explicit, in SI units, and either fixed or drawn per
//! run from a distribution. Draws come from a generator seeded by (study
//! seed, run index) alone ([`crate::streams`]), so a run's sensors do not
//! depend on which thread or in which order it runs.

pub mod acquire;
pub mod bias;
pub mod draw;
pub(crate) mod normal;
pub mod reading;
pub mod terms;
pub mod texture;
pub mod truth;
