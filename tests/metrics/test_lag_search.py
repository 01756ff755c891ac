"""The certification correlation's bounded lag search against the full
search of every lag, bit for bit, on 10,000 random pairs of IRI-filtered
profiles: runs against their reference and against each other, with scale
errors, white noise, slow drift and lag errors up to and past the search
window's edge, on short and long records; and the certification's
search, whose pairs are bounded through their reference, on each group's
runs."""

import numpy as np

import rpms
from rpms import _core
from rpms.metrics.roughness import iri_filter

PAIRS = 10_000


def _groups(rng: np.random.Generator):
    """Groups of (a, b) pairs of filtered series of one length, with their
    lag search (the bounded search takes a group sixteen at a time), until
    there are PAIRS pairs."""
    roads = [rpms.Road.iso8608(c, length=400.0, seed=s) for s, c in enumerate("ABCDABCD")]
    grid = np.arange(0.0, 399.0, 0.01)
    elevations = [np.interp(grid, r.distance, r.elevation) for r in roads]
    made = 0
    while made < PAIRS:
        # Mostly 12 to 40 m, one group in ten a 161 m certification section.
        n = 16_101 if rng.random() < 0.1 else int(rng.integers(1_200, 4_000))
        max_lag = int(rng.choice([2, 10, 50, 50, 50, 120]))
        z = elevations[rng.integers(len(elevations))]
        start = int(rng.integers(200, z.size - n - 200))
        runs = []
        for _ in range(int(rng.integers(8, 40))):
            u = rng.random()
            shift = (max_lag if u < 0.15 else -max_lag if u < 0.3 else max_lag + 5 if u < 0.35
                     else int(rng.integers(-max_lag, max_lag + 1)))
            gain = rng.uniform(0.7, 1.3)
            noise = 10.0 ** rng.uniform(-6, -3.5)
            drift = rng.uniform(0, 2e-3) * np.sin(np.arange(n) * 0.01 / rng.uniform(3, 30) + rng.uniform(0, 6.3))
            measured = gain * z[start + shift:start + shift + n] + rng.normal(0, noise, n) + drift
            runs.append(iri_filter(measured, 0.01))
        reference = iri_filter(z[start:start + n], 0.01)
        # Every run against the reference, and every third against another run.
        pairs = [(run, reference) for run in runs] + [(run, runs[(k + 1) % len(runs)]) for k, run in
                                                      enumerate(runs) if k % 3 == 0]
        made += len(pairs)
        yield max_lag, pairs, runs, reference


def test_the_bounded_search_gives_the_full_searchs_bits_on_ten_thousand_pairs():
    rng = np.random.default_rng(2026_12_24)
    total, scores = 0, []
    for max_lag, pairs, _, _ in _groups(rng):
        bounded, full = _core._testing.lag_searches([a for a, _ in pairs], [b for _, b in pairs], max_lag)
        np.testing.assert_array_equal(bounded.view(np.uint64), full.view(np.uint64), err_msg=f"max_lag {max_lag}")
        assert np.all((full > -1.0) & (full <= 1.0))
        total += len(pairs)
        scores.append(full)
    assert total >= PAIRS
    # The pairs span the verdict's range, not only near-perfect ones.
    scores = np.concatenate(scores)
    assert scores.min() < 0.5 and scores.max() > 0.99


def test_the_certifications_search_through_the_reference_gives_the_full_searchs_bits():
    # Each group's first dozen runs as a device's repeat runs: every run
    # against the reference and every pair of runs, as certification takes
    # them (more than 10,000 comparisons in all).
    rng = np.random.default_rng(2026_12_25)
    total, scores = 0, []
    for max_lag, _, runs, reference in _groups(rng):
        through, full = _core._testing.certification_searches(runs[:12], reference, max_lag)
        np.testing.assert_array_equal(through.view(np.uint64), full.view(np.uint64), err_msg=f"max_lag {max_lag}")
        total += len(full)
        scores.append(full)
    assert total >= PAIRS
    scores = np.concatenate(scores)
    assert scores.min() < 0.5 and scores.max() > 0.99
