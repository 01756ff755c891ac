//! Metrics of a measured profile against its reference: one home for their
//! arithmetic ([`compare`], and [`compare_lanes`] for the batch kernel) and
//! for their names and units ([`METRICS`], the study's metric columns).

use crate::chain::filter::Lanes;
use crate::chain::measure::Profile;
use crate::check;
use crate::error::{invalid, Error, Result};

/// Per-run metrics of measured against reference, SI units (m).
#[derive(Debug, Clone, Copy)]
pub struct Metrics {
    pub rms_error: f64,
    pub max_error: f64,
    /// Pearson correlation, as a fraction (0 for a constant measured
    /// profile: it follows nothing of the reference).
    pub correlation: f64,
    pub reference_rms: f64,
    /// Share of the profile's samples with a valid laser reading, fraction
    /// (the rest were drop-outs or spikes, filled by the robust chain).
    pub valid_share: f64,
    /// Certification cross-correlation of the IRI-filtered profiles
    /// ([`crate::metrics::standards`]), fraction; NaN unless the batch computes the
    /// standard metrics ([`crate::Batch::with_standard_metrics`]).
    pub certification: f64,
    /// IRI error, `(IRI_measured - IRI_reference) / IRI_reference`,
    /// fraction; NaN unless the batch computes the standard metrics.
    pub iri_error: f64,
}

/// Field by field; a standard metric that was not computed (NaN) equals
/// another not computed, so runs compare equal whether or not a batch
/// computes the standard metrics, as long as both agree.
impl PartialEq for Metrics {
    fn eq(&self, o: &Self) -> bool {
        let absent_or_eq = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
        self.rms_error == o.rms_error
            && self.max_error == o.max_error
            && self.correlation == o.correlation
            && self.reference_rms == o.reference_rms
            && self.valid_share == o.valid_share
            && absent_or_eq(self.certification, o.certification)
            && absent_or_eq(self.iri_error, o.iri_error)
    }
}

impl Metrics {
    /// These metrics with the correlation of an exactly constant measured
    /// profile (0/0) set to 0: it follows nothing of the reference. Applied
    /// to each run's result rather than inside the kernel's lane loop, where
    /// a branch costs the batch about a tenth of its speed.
    pub(crate) fn defined(mut self) -> Self {
        if !self.correlation.is_finite() {
            self.correlation = 0.0;
        }
        self
    }
}

/// One metric as a study table holds it.
#[derive(Debug, Clone, Copy)]
pub struct MetricInfo {
    /// Column name, unit in the name (`rms_error_mm`).
    pub name: &'static str,
    pub unit: &'static str,
    /// Column value = `scale * (get)(metrics)`: SI to the column's unit.
    pub scale: f64,
    pub doc: &'static str,
    pub get: fn(&Metrics) -> f64,
    /// A standard metric: needs the grid step, so [`compare`] leaves it out
    /// and a batch computes it only when asked
    /// ([`crate::Batch::with_standard_metrics`]).
    pub standard: bool,
}

impl MetricInfo {
    /// The metric in its column's unit.
    pub fn value(&self, m: &Metrics) -> f64 {
        self.scale * (self.get)(m)
    }
}

/// The metrics of every run, in column order.
pub const METRICS: &[MetricInfo] = &[
    MetricInfo {
        name: "rms_error_mm", unit: "mm", scale: 1e3,
        doc: "root mean square of measured minus reference",
        get: |m| m.rms_error, standard: false,
    },
    MetricInfo {
        name: "max_error_mm", unit: "mm", scale: 1e3,
        doc: "largest absolute difference of measured and reference",
        get: |m| m.max_error, standard: false,
    },
    MetricInfo {
        name: "correlation_pct", unit: "%", scale: 100.0,
        doc: "Pearson correlation of measured with reference",
        get: |m| m.correlation, standard: false,
    },
    MetricInfo {
        name: "reference_rms_mm", unit: "mm", scale: 1e3,
        doc: "root mean square of the reference",
        get: |m| m.reference_rms, standard: false,
    },
    MetricInfo {
        name: "valid_pct", unit: "%", scale: 100.0,
        doc: "share of the profile with a valid laser reading (drop-outs and spikes are filled)",
        get: |m| m.valid_share, standard: false,
    },
    MetricInfo {
        name: "certification_pct", unit: "%", scale: 100.0,
        doc: "certification cross-correlation of the IRI-filtered profiles (Karamihas 2004; AASHTO R 56, ASTM E950)",
        get: |m| m.certification, standard: true,
    },
    MetricInfo {
        name: "iri_error_pct", unit: "%", scale: 100.0,
        doc: "IRI of measured minus IRI of reference, over the reference's IRI (ASTM E1926)",
        get: |m| m.iri_error, standard: true,
    },
];

/// The metrics [`compare`] computes: all but the standard ones.
pub fn plain_metrics() -> impl Iterator<Item = &'static MetricInfo> {
    METRICS.iter().filter(|m| !m.standard)
}

/// Metrics over the samples two profiles on one grid share, all but the
/// standard ones (NaN here: they need the grid step; see
/// [`crate::metrics::standards`]). Refuses fewer
/// than two shared samples and a constant reference (no correlation is
/// defined against it), so no metric comes back NaN.
pub fn compare(measured: &Profile, reference: &Profile) -> Result<Metrics> {
    let n = measured.elevation.len().min(reference.elevation.len());
    if n < 2 {
        return Err(Error::Shape { name: "measured".into(), reason: format!("the profiles share {n} samples; need at least 2") });
    }
    for (name, v) in [("measured", &measured.elevation[..n]), ("reference", &reference.elevation[..n])] {
        check::all_finite(name, v)?;
    }
    check_reference(&reference.elevation[..n])?;
    Ok(compare_lanes(measured.elevation.as_chunks::<1>().0, &reference.elevation)[0].defined())
}

/// A reference must vary: against a constant one the correlation is 0/0.
pub(crate) fn check_reference(r: &[f64]) -> Result<()> {
    if r.len() < 2 {
        return Err(Error::Shape { name: "reference".into(), reason: format!("has {} samples; need at least 2", r.len()) });
    }
    if r.windows(2).all(|w| w[0] == w[1]) {
        return Err(invalid("reference", "is constant, so no correlation with it is defined; use a longer or rougher road"));
    }
    Ok(())
}

/// What [`compare_lanes`] needs of the reference alone, over its first `n`
/// samples: the same for every run of a case, so the batch kernel computes
/// it once per case.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ReferenceStats {
    /// The reference's first `n` samples (m).
    r: Vec<f64>,
    /// `r - mean(r)` per sample (m).
    centred: Vec<f64>,
    /// `sum (r - mean)^2` and `sum r^2` (m^2).
    srr: f64,
    sr2: f64,
}

impl ReferenceStats {
    pub(crate) fn new(r: &[f64], n: usize) -> Self {
        let r = &r[..n];
        let nf = n as f64;
        let mut sum_r = 0.0;
        for b in r {
            sum_r += b;
        }
        let mean_r = sum_r / nf;
        let (mut srr, mut sr2) = (0.0, 0.0);
        let centred = r
            .iter()
            .map(|b| {
                let db = b - mean_r;
                srr += db * db;
                sr2 += b * b;
                db
            })
            .collect();
        ReferenceStats { r: r.to_vec(), centred, srr, sr2 }
    }

    /// Samples covered.
    pub(crate) fn len(&self) -> usize {
        self.r.len()
    }
}

/// [`compare`] for each lane of `m` against one reference `r` (at least 2
/// shared samples, not constant). The correlation of a constant lane is
/// left 0/0 here; see [`Metrics::defined`].
pub(crate) fn compare_lanes<const K: usize>(m: &[Lanes<K>], r: &[f64]) -> [Metrics; K] {
    compare_lanes_with(m, &ReferenceStats::new(r, m.len().min(r.len())))
}

/// [`compare_lanes`] with the reference's part done (`stats` over the
/// samples `m` and the reference share): two passes over `m` (means, error
/// sums and maxima; then centred sums), the same arithmetic for every lane.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn compare_lanes_with<const K: usize>(m: &[Lanes<K>], stats: &ReferenceStats) -> [Metrics; K] {
    let n = stats.len();
    let m = &m[..n];
    let nf = n as f64;
    let (mut sum_m, mut se, mut max) = ([0.0; K], [0.0; K], [0.0f64; K]);
    // One simple loop per operation vectorises where a fused one does not.
    for (a, &b) in m.iter().zip(&stats.r) {
        let mut e = [0.0; K];
        for l in 0..K {
            sum_m[l] += a[l];
        }
        for l in 0..K {
            e[l] = a[l] - b;
        }
        for l in 0..K {
            se[l] += e[l] * e[l];
        }
        for l in 0..K {
            max[l] = max[l].max(e[l].abs());
        }
    }
    let mean_m: Lanes<K> = std::array::from_fn(|l| sum_m[l] / nf);
    let (mut smm, mut smr) = ([0.0; K], [0.0; K]);
    for (a, &db) in m.iter().zip(&stats.centred) {
        let mut da = [0.0; K];
        for l in 0..K {
            da[l] = a[l] - mean_m[l];
        }
        for l in 0..K {
            smm[l] += da[l] * da[l];
        }
        for l in 0..K {
            smr[l] += da[l] * db;
        }
    }
    std::array::from_fn(|l| Metrics {
        rms_error: (se[l] / nf).sqrt(),
        max_error: max[l],
        correlation: smr[l] / (smm[l] * stats.srr).sqrt(),
        reference_rms: (stats.sr2 / nf).sqrt(),
        valid_share: 1.0,
        certification: f64::NAN,
        iri_error: f64::NAN,
    })
}
