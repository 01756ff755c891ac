"""The comparison metrics of profiler certification (AASHTO R 56 with
ASTM E950-22), computed in the Rust core (``rpms_core::standards``).

**IRI filter** (:func:`rpms.metrics.roughness.iri_filter`; ASTM E1926): the
golden quarter car's output series, whose mean absolute value times 1000
is the IRI (m/km) that :func:`rpms.iri` reports, bit for bit.

**Certification correlation** (Karamihas, "Development of cross correlation
for objective comparison of profiles", UMTRI 2002; Int. J. Vehicle Design
36 (2/3), 2004; the method of ProVAL and of AASHTO R 56 / ASTM E950-22):
both profiles are IRI-filtered; at every lag ``k`` within ``+-max_lag_m``
the overlapping samples (``n - |k|`` pairs) give

    rho(k) = S_ab / sqrt(S_aa S_bb)               (Pearson over the overlap)
    c(k)   = rho(k) min(s_a, s_b) / max(s_a, s_b) = S_ab / max(S_aa, S_bb)

with ``S_ab`` the sum of the products of the deviations from the overlap's
means and ``s`` the overlap's standard deviations; the score is the largest
``c(k)``, in %. The amplitude penalty makes a profile 0.7 times the road
score 70 % (Pearson: 100 %). Confirmed from the literature we could reach:
the IRI pre-filter, the lag search and the smaller-over-larger standard
deviation penalty. Not verified against the primary text: means removed per
overlap (here, as Pearson does) and the penalty taken per lag (here) rather
than at the lag of the largest ``rho`` (the two differ well below 0.1 % for
lags of decimetres). The default lag search, :data:`DEFAULT_MAX_LAG_M`
(0.5 m), is our choice (the order of a photocell-started run's offset; not
ProVAL's documented default).

**IRI error**: ``100 (IRI_measured - IRI_reference) / IRI_reference`` (%).

The certification thresholds commonly quoted for R 56 (92 % repeatability,
90 % accuracy) are applied by :mod:`rpms.certify`, not here.
"""

from __future__ import annotations

import numpy as np

from rpms import _validation
from rpms import _core
from rpms.metrics.roughness import BASE_LENGTH, INIT_LENGTH

#: Default lag search of the certification correlation, m (the core's
#: ``rpms_core::standards::DEFAULT_MAX_LAG_M``; our choice, see above).
DEFAULT_MAX_LAG_M: float = float(_core.DEFAULT_MAX_LAG_M)
#: Shortest compared record (m) on which the standard metrics are defined:
#: the IRI's 11 m initialisation and one moving-average base. Shorter
#: records have none (:func:`rpms.metrics.comparison.compare` gives None, studies
#: leave the columns out).
MIN_LENGTH_M: float = INIT_LENGTH + BASE_LENGTH


def _elevation(name: str, value) -> np.ndarray:
    return np.ascontiguousarray(_validation.vector(name, value, min_len=2), dtype=np.float64)


def certification_correlation(measured, reference, dx: float, *, max_lag_m: float = DEFAULT_MAX_LAG_M) -> float:
    """Certification cross-correlation (%) of ``measured`` with ``reference``
    (elevations, m, on one grid of ``dx`` m, equal lengths, longer than
    11 m): see the module docstring. Symmetric; 100 for identical profiles.
    Raises ValueError naming the bad argument (NaN, too short, unequal
    lengths, a constant profile, ``dx <= 0``, a negative ``max_lag_m`` or one
    that leaves less than half of the record overlapping)."""
    return _standard_metrics(measured, reference, dx, max_lag_m)[0]


def standard_metrics(measured, reference, dx: float, *, max_lag_m: float = DEFAULT_MAX_LAG_M) -> tuple[float, float]:
    """``(certification_pct, iri_error_pct)`` of ``measured`` against
    ``reference`` (m, one grid of ``dx`` m, equal lengths, longer than
    11.25 m), each profile through the golden car once: the bits of
    :func:`certification_correlation` and :func:`iri_error_pct`, for half
    the work. Raises ValueError as they do."""
    certification_pct, im, ir = _standard_metrics(measured, reference, dx, max_lag_m)
    return certification_pct, _iri_error_pct(im, ir)


def _standard_metrics(measured, reference, dx: float, max_lag_m: float) -> tuple[float, float, float]:
    """The core's one pass: certification (%) and the two IRIs (m/km)."""
    m, r = _elevation("measured", measured), _elevation("reference", reference)
    lag = _validation.non_negative("max_lag_m", max_lag_m)
    certification, im, ir = _core.standard_metrics(m, r, _validation.positive("dx", dx), lag)
    return 100.0 * float(certification), im, ir


def _iri_error_pct(im: float, ir: float) -> float:
    if ir == 0.0:
        raise ValueError("reference: has an IRI of 0 (a flat or inclined plane), so no IRI error is defined against it")
    return 100.0 * (im - ir) / ir


def iri_error_pct(measured, reference, dx: float) -> float:
    """IRI error (%): ``100 (IRI_measured - IRI_reference) / IRI_reference``
    of two profiles (m) every ``dx`` m (ASTM E1926 IRI, :func:`rpms.iri`)."""
    from rpms.metrics.roughness import iri

    im = iri(_elevation("measured", measured), dx=dx).iri
    ir = iri(_elevation("reference", reference), dx=dx).iri
    return _iri_error_pct(im, ir)
