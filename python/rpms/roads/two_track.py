"""Two-track random roads: left and right wheel-track profiles with a
prescribed coherence between them.

A :class:`TwoTrackRoad` holds two :class:`~rpms.roads.road.Road` profiles on one
distance grid, ``track_width`` m apart. :meth:`TwoTrackRoad.iso8608` builds
a pair whose tracks each follow the ISO 8608 spectrum of
:meth:`Road.iso8608 <rpms.roads.road.Road.iso8608>` and whose coherence at each
spatial frequency is that of an isotropic surface
(:func:`isotropic_coherence`), a constant, or any function of frequency.

Coherence here is the real correlation coefficient ``rho(n)`` of the two
tracks' Fourier components at spatial frequency ``n`` (cycles/m); the
magnitude-squared coherence a spectral estimator (``scipy.signal.coherence``)
returns is ``rho(n)**2``.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import special

from rpms import _validation
from rpms.roads.road import Road, iso8608_plan

#: Default track width, m (a passenger car's wheel-track spacing).
DEFAULT_TRACK_WIDTH = 1.45


def _waviness(waviness: object) -> float:
    # Same range as Road.iso8608; the isotropic model needs w > 0 (nu = w/2 > 0).
    w = _validation.finite("waviness", waviness)
    if not 0.0 < w < 5.0:
        raise ValueError(f"waviness: must lie in (0, 5), got {w}")
    return w


def isotropic_coherence(n, track_width: float, waviness: float = 2.0):
    """Left/right coherence ``rho(n)`` of an isotropic random surface, for two
    parallel tracks ``track_width`` m apart, at spatial frequencies ``n``
    (cycles/m, >= 0). Dimensionless, in [0, 1]; a float for scalar ``n``,
    else an array of ``n``'s shape.

    The surface's longitudinal displacement PSD is
    ``Gd(n) = Gd(n0) (n/n0)^-w`` (``w`` = ``waviness``), as in ISO 8608;
    ``Gd(n0)`` cancels out of the coherence.

    Derivation (isotropic road model of Dodds and Robson, "The description
    of road surface roughness", J. Sound Vib. 31(2), 1973, and Kamash and
    Robson, "The application of isotropy in road surface modelling",
    J. Sound Vib. 57(1), 1978). Let ``S(n, m)`` be the 2-D PSD of the
    surface, ``n`` longitudinal and ``m`` lateral spatial frequency
    (cycles/m). Isotropy makes ``S`` depend on ``k = sqrt(n^2 + m^2)`` only;
    take ``S = C k^-(w+1)``. Then the PSD of one longitudinal line is::

        G(n) = int S(n, m) dm = C n^-w int (1 + t^2)^-(w+1)/2 dt   (m = n t)

    which is ``proportional to n^-w`` as required. The cross-spectrum of two
    lines a distance ``B`` apart is ``int S(n, m) exp(i 2 pi m B) dm``
    (real, since ``S`` is even in ``m``); with ``nu = w/2``::

        G_LR(n) = 2 C int_0^inf cos(2 pi B m) (m^2 + n^2)^-(nu + 1/2) dm

    and the integral (Gradshteyn and Ryzhik 3.771.2)
    ``int_0^inf cos(b x) (x^2 + a^2)^-(nu+1/2) dx
    = sqrt(pi) / Gamma(nu + 1/2) (b / 2a)^nu K_nu(a b)``, with ``a = n``,
    ``b = 2 pi B``, divided by its limit at ``B = 0``
    (``sqrt(pi) Gamma(nu) / (2 Gamma(nu + 1/2)) a^-2nu``), gives::

        rho(n) = G_LR(n) / G(n) = 2^(1-nu) / Gamma(nu) * x^nu K_nu(x),
        x = 2 pi n B

    (for ``w = 2``: ``rho = x K_1(x)``). ``rho`` is 1 at ``x = 0``, falls
    monotonically (``d/dx [x^nu K_nu(x)] = -x^nu K_(nu-1)(x) < 0``) and goes
    to 0 for wavelengths short against the track width. The tests check the
    closed form against numerical integration of ``S``.
    """
    w = _waviness(waviness)
    b = _validation.non_negative("track_width", track_width)
    try:
        n_arr = np.array(n, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"n: expected spatial frequencies as numbers ({exc})") from None
    if np.any(~np.isfinite(n_arr)):
        raise ValueError("n: spatial frequencies must be finite")
    if np.any(n_arr < 0.0):
        raise ValueError(f"n: spatial frequencies must not be negative, got {n_arr.min()}")
    nu = 0.5 * w
    x = 2.0 * np.pi * n_arr * b
    rho = np.ones_like(x)  # the x = 0 limit
    # Beyond x = 1000, rho < 1000^2.5 e^-1000 underflows to 0 for every
    # allowed nu; kve also returns NaN for x above ~1e9.
    rho[x >= 1e3] = 0.0
    mid = (x > 0.0) & (x < 1e3)
    xm = x[mid]
    # x^nu K_nu(x) in logs, with the exponentially scaled kve(nu, x) =
    # kv(nu, x) e^x and gammaln: kv alone overflows for tiny x, where
    # x^nu * kv(nu, x) would give 0 * inf = NaN.
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        k = special.kve(nu, xm)
        log_rho = (1.0 - nu) * np.log(2.0) - special.gammaln(nu) + nu * np.log(xm) + np.log(k) - xm
        r = np.exp(log_rho)
    r[np.isinf(k)] = 1.0  # x so small that K_nu overflows: rho is 1 to double precision
    rho[mid] = np.clip(r, 0.0, 1.0)  # clip rounding just above 1 at small x
    return rho[()]


def _coherence_values(coherence, n: np.ndarray, track_width: float, waviness: float) -> np.ndarray:
    """``rho`` at frequencies ``n`` (cycles/m) from the ``coherence`` argument."""
    if isinstance(coherence, str):
        if coherence != "isotropic":
            raise ValueError(
                f"coherence: expected 'isotropic', a number in [0, 1] or a callable, got {coherence!r}"
            )
        return isotropic_coherence(n, track_width, waviness)
    if isinstance(coherence, bool):
        raise TypeError("coherence: expected 'isotropic', a number in [0, 1] or a callable, got bool")
    if isinstance(coherence, numbers.Real):
        c = _validation.finite("coherence", coherence)
        if not 0.0 <= c <= 1.0:
            raise ValueError(f"coherence: a constant coherence must lie in [0, 1], got {c}")
        return np.full_like(n, c)
    if callable(coherence):
        try:
            rho = np.broadcast_to(np.asarray(coherence(n.copy()), dtype=float), n.shape).copy()
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"coherence: the callable must return numbers for an array of {n.size} frequencies ({exc})"
            ) from None
        bad = ~np.isfinite(rho) | (rho < 0.0) | (rho > 1.0)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"coherence: the callable must return values in [0, 1]; got {rho[i]} at n = {n[i]} cycles/m"
            )
        return rho
    raise TypeError(
        f"coherence: expected 'isotropic', a number in [0, 1] or a callable, got {type(coherence).__name__}"
    )


@dataclass(frozen=True, eq=False)
class TwoTrackRoad:
    """Left and right wheel-track profiles (m) on one distance grid (m),
    ``track_width`` m apart.

    Build one with :meth:`iso8608` (correlated random tracks), :meth:`same`
    (both tracks one road) or :meth:`from_roads`.
    """

    left: Road
    right: Road
    track_width: float = DEFAULT_TRACK_WIDTH  #: lateral distance between the tracks, m
    name: str = "two-track road"

    def __post_init__(self) -> None:
        for pname in ("left", "right"):
            if not isinstance(getattr(self, pname), Road):
                raise TypeError(f"{pname}: expected a Road, got {type(getattr(self, pname)).__name__}")
        dl, dr = self.left.distance, self.right.distance
        if dl.shape != dr.shape:
            raise ValueError(
                f"right: {dr.size} samples do not match the left track's {dl.size}; "
                "both tracks need the same distance grid"
            )
        tol = 1e-9 * max(1.0, float(np.max(np.abs(dl))))
        if not np.allclose(dl, dr, rtol=0.0, atol=tol):
            k = int(np.argmax(np.abs(dl - dr)))
            raise ValueError(
                f"right: distance {dr[k]} m at sample {k} differs from the left track's {dl[k]} m; "
                "both tracks need the same distance grid"
            )
        object.__setattr__(self, "track_width", _validation.positive("track_width", self.track_width))
        object.__setattr__(self, "name", str(self.name))

    # ---------------------------------------------------------------- basics
    @property
    def distance(self) -> np.ndarray:
        """Sample distances shared by both tracks, m (read-only)."""
        return self.left.distance

    @property
    def dx(self) -> float:
        """Sample spacing, m. ValueError if the grid is not uniform."""
        steps = np.diff(self.distance)
        if not np.allclose(steps, steps[0], rtol=1e-6, atol=0.0):
            raise ValueError("dx: the distance grid is not uniformly spaced")
        return float(steps[0])

    @property
    def length(self) -> float:
        """end - start, m."""
        return self.left.length

    # ----------------------------------------------------------- generators
    @classmethod
    def iso8608(
        cls,
        road_class: str | None = "C",
        *,
        track_width: float = DEFAULT_TRACK_WIDTH,
        length: float = 100.0,
        dx: float = 0.01,
        seed: int = 0,
        gd_n0: float | None = None,
        waviness: float = 2.0,
        band: tuple[float, float] | None = None,
        coherence: str | float | Callable[[np.ndarray], np.ndarray] = "isotropic",
    ) -> TwoTrackRoad:
        """Two random ISO 8608 tracks ``track_width`` m apart, reproducible from
        ``seed``.

        Each track has the spectrum of :meth:`Road.iso8608` with the same
        arguments (``Gd(n) = Gd(n0) (n/n0)^-w``, m^3, over ``band``
        cycles/m, on the same generation length), and the left track *is*
        ``Road.iso8608(road_class, length=..., dx=..., seed=..., gd_n0=...,
        waviness=..., band=...)``, sample for sample. At each harmonic
        ``n`` the right track's complex component is
        ``rho(n) L + sqrt(1 - rho(n)^2) I``, with ``L`` the left track's
        component and ``I`` one of the same amplitude and its own uniformly
        random phase, drawn after the left phases. So both tracks have the
        target PSD (the right one in expectation: its power at a single
        harmonic scatters around the target, as a Gaussian road's does) and
        their cross-spectrum is ``rho(n) Gd(n)``, i.e. coherence ``rho``.

        ``coherence`` gives ``rho``: ``"isotropic"`` for
        :func:`isotropic_coherence` with this ``track_width`` and
        ``waviness``; a number in [0, 1] for a constant (1: identical
        tracks, 0: independent ones); or a callable mapping an array of
        spatial frequencies (cycles/m) to values in [0, 1].
        """
        # Road.iso8608's own checks, spectrum and generator, so the left
        # track reproduces it exactly.
        plan = iso8608_plan(road_class, length=length, dx=dx, seed=seed, gd_n0=gd_n0, waviness=waviness, band=band)
        b = _validation.positive("track_width", track_width)
        in_band = plan.in_band
        # Evaluate (and check) the coherence before drawing anything.
        rho = np.zeros_like(plan.freqs)
        rho[in_band] = _coherence_values(coherence, plan.freqs[in_band], b, plan.waviness)
        # Left phases first, exactly as Road.iso8608 draws them; the right
        # track's independent phases come after, so they never shift the left.
        phases = plan.rng.uniform(0.0, 2.0 * np.pi, size=plan.freqs.size)
        phases_indep = plan.rng.uniform(0.0, 2.0 * np.pi, size=plan.freqs.size)
        spec_left = plan.spectrum(phases)
        spec_indep = plan.spectrum(phases_indep)
        # E|R|^2 = (rho^2 + 1 - rho^2) A^2 and E[R conj(L)] = rho A^2; rho = 1
        # gives R = L bit for bit (1.0 * L + 0.0 * I).
        spec_right = rho * spec_left + np.sqrt(1.0 - rho**2) * spec_indep
        name = f"ISO 8608 {plan.label} (seed {seed})"
        return cls(
            Road(plan.s, plan.synthesise(spectrum=spec_left), name=f"{name} left"),
            Road(plan.s, plan.synthesise(spectrum=spec_right), name=f"{name} right"),
            b,
            f"{name} two-track",
        )

    @classmethod
    def same(cls, road: Road, track_width: float = DEFAULT_TRACK_WIDTH, *, name: str | None = None) -> TwoTrackRoad:
        """Both tracks the given road (coherence 1 at every frequency)."""
        if not isinstance(road, Road):
            raise TypeError(f"road: expected a Road, got {type(road).__name__}")
        return cls(road, road, track_width, road.name if name is None else name)

    @classmethod
    def from_roads(
        cls, left: Road, right: Road, track_width: float, *, name: str | None = None
    ) -> TwoTrackRoad:
        """A pair from two roads on the same distance grid, ``track_width`` m apart."""
        if name is None:
            name = f"{getattr(left, 'name', 'left')} / {getattr(right, 'name', 'right')}"
        return cls(left, right, track_width, name)

    # -------------------------------------------------------------- analysis
    def coherence_estimate(self, nperseg: int | None = None):
        """Estimated magnitude-squared coherence of the two tracks by Welch's
        method (``scipy.signal.coherence``, linear detrend): ``(n, msc)`` in
        cycles/m and dimensionless, to compare with ``rho(n)**2``.

        ``nperseg`` is the segment length in samples; the default (an eighth
        of the road, at most 4096) keeps about 15 half-overlapping segments,
        since with one segment the estimate is 1 everywhere. The estimate is
        biased up by about 1/(number of segments) where the true coherence
        is small. Needs a uniform grid.
        """
        from scipy.signal import coherence

        dx = self.dx
        size = self.distance.size
        if nperseg is None:
            nperseg = max(2, min(size // 8, 2**12))
        elif isinstance(nperseg, bool) or not isinstance(nperseg, (int, np.integer)):
            raise TypeError(f"nperseg: expected an integer, got {type(nperseg).__name__}")
        elif not 2 <= nperseg <= size:
            raise ValueError(f"nperseg: must lie in [2, {size}] (the number of samples), got {nperseg}")
        return coherence(
            self.left.elevation,
            self.right.elevation,
            fs=1.0 / dx,
            nperseg=int(nperseg),
            detrend="linear",
        )

    def plot(self, ax=None):
        """Both tracks' elevation (mm) over distance (m). Returns the figure;
        never calls ``show()``."""
        from rpms.plotting import _axes

        fig, ax = _axes(ax)
        ax.plot(self.distance, self.left.elevation * 1e3, lw=0.8, label="left track")
        ax.plot(self.distance, self.right.elevation * 1e3, lw=0.8, label="right track")
        ax.set_xlabel("distance (m)")
        ax.set_ylabel("elevation (mm)")
        ax.set_title(f"{self.name} (track width {self.track_width:g} m)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
        return fig
