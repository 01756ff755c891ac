"""Road inputs: longitudinal elevation profiles sampled along distance.

A :class:`Road` is elevation (m) at strictly increasing distances (m); the
vehicle sees it by linear interpolation between samples. Discontinuous
events (steps, rectangular obstacles) are therefore a one-sample ramp on the
grid they are built on: use a fine ``dx`` where the edge matters.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rpms import _validation
from rpms import units

#: ISO 8608 class geometric means of Gd(n0) at n0 = 0.1 cycles/m, m^3. Class
#: limits are half and double these values (not the values themselves).
ISO_8608_GD_N0: dict[str, float] = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
}
#: ISO 8608 reference spatial frequency, cycles/m.
ISO_8608_N0 = 0.1
#: Spatial frequency (cycles/m) below which the road's spectrum is taken as
#: flat: ISO 8608's lowest (0.011 cycles/m) rounded; it keeps the road
#: stationary, and lies a decade below the default 20 m cut-off.
ROAD_FLAT_BELOW = 0.01


def road_spectrum(road, name: str = "road") -> tuple[float, float]:
    """``(Gd(n0) in m^3, waviness)`` of an ISO 8608 class letter, a
    ``Gd(n0)`` (waviness 2) or a ``(Gd(n0), waviness)`` pair; ``name`` is
    the parameter an error names."""
    if isinstance(road, str):
        if road not in ISO_8608_GD_N0:
            raise ValueError(f"{name}: expected an ISO 8608 class ({', '.join(ISO_8608_GD_N0)}) or Gd(n0) in m^3, "
                             f"got {road!r}")
        return ISO_8608_GD_N0[road], 2.0
    if isinstance(road, tuple):
        if len(road) != 2:
            raise ValueError(f"{name}: expected (Gd(n0), waviness), got {road!r}")
        return _validation.positive(name, road[0]), _validation.positive(f"{name} waviness", road[1])
    return _validation.positive(name, road), 2.0


def iso8608_psd(n, gd_n0: float, waviness: float = 2.0) -> np.ndarray:
    """Target displacement PSD ``Gd(n) = Gd(n0) (n/n0)^-w``, m^3, at spatial
    frequencies ``n`` (cycles/m)."""
    return gd_n0 * (np.asarray(n, dtype=float) / ISO_8608_N0) ** (-waviness)


#: Peak memory of a road generator per sample, bytes: about eight float64
#: arrays of the grid's size (grid, spectrum, phases, profile, Road's copies).
GENERATOR_BYTES_PER_SAMPLE = 64


def _grid(length: float, dx: float) -> np.ndarray:
    length = _validation.positive("length", length)
    dx = _validation.positive("dx", dx)
    n = int(np.floor(length / dx + 1e-9))
    if n < 1:
        raise ValueError(f"dx: step {dx} m is longer than the road ({length} m)")
    _validation.check_memory("length", GENERATOR_BYTES_PER_SAMPLE * (n + 1.0), _validation.memory_limit_bytes())
    return np.arange(n + 1) * dx


def _placed(s: np.ndarray, position: float, extent: float, what: str, extent_name: str | None) -> None:
    """Refuses a feature from ``position`` over ``extent`` m (its width or
    ramp length; 0 for a step) that does not lie on the road's grid ``s``:
    a feature beyond the end leaves a flat road, one across the end only
    part of itself, and one narrower than the step falls between samples."""
    end = float(s[-1])
    if position + extent > end or (extent == 0.0 and position >= end):
        span = f"{position:g} m" if extent == 0.0 else f"{position:g} to {position + extent:g} m"
        need = "below the road's length" if extent == 0.0 else f"at most the road's length less the {extent_name}"
        raise ValueError(f"position: the {what} ({span}) is not on the {end:g} m road; choose a position {need}, "
                         f"or a longer road (length)")
    dx = float(s[1] - s[0])
    if extent_name is not None and extent < dx:
        raise ValueError(f"{extent_name}: {extent:g} m is shorter than the road's step dx = {dx:g} m, so the {what} "
                         "falls between its samples; choose a longer one or a smaller dx")


class Iso8608Plan:
    """The spectrum of an ISO 8608 road before its random phases: the grid
    ``s`` (m), the harmonics ``freqs`` (cycles/m) of a generation length of
    ``n_gen`` samples, each harmonic's cosine amplitude ``amp`` (m; zero
    outside the band), the class ``label``, and the seeded generator
    ``rng`` that draws the phases (shared so that several tracks draw from
    one stream in a fixed order)."""

    def __init__(self, s, freqs, amp, n_gen, gd, waviness, label, rng):
        self.s, self.freqs, self.amp, self.n_gen = s, freqs, amp, n_gen
        self.gd, self.waviness, self.label, self.rng = gd, waviness, label, rng

    @property
    def in_band(self) -> np.ndarray:
        return self.amp > 0

    def spectrum(self, phases: np.ndarray) -> np.ndarray:
        """The irfft input for ``phases``: irfft(X)[m] = (1/N) sum_k X_k
        e^{2 pi i k m / N} (Hermitian), so X_k = N A_k e^{i phi_k} / 2 gives
        sum_k A_k cos(2 pi n_k s + phi_k)."""
        return 0.5 * self.n_gen * self.amp * np.exp(1j * phases)

    def synthesise(self, phases=None, spectrum=None) -> np.ndarray:
        """The profile (m) on ``s`` from ``phases`` or a ready ``spectrum``."""
        x = self.spectrum(phases) if spectrum is None else spectrum
        return np.fft.irfft(x, n=self.n_gen)[: self.s.size]


def iso8608_plan(road_class, *, length, dx, seed, gd_n0=None, waviness=2.0, band=None) -> Iso8608Plan:
    """Checks the arguments of :meth:`Road.iso8608` and builds its spectrum."""
    if gd_n0 is None:
        if road_class not in ISO_8608_GD_N0:
            raise ValueError(
                f"road_class: expected one of {''.join(ISO_8608_GD_N0)}, got {road_class!r}"
            )
        gd = ISO_8608_GD_N0[road_class]
    else:
        gd = _validation.positive("gd_n0", gd_n0)
    w = _validation.finite("waviness", waviness)
    if not 0.0 < w < 5.0:
        raise ValueError(f"waviness: must lie in (0, 5), got {w}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise TypeError(f"seed: expected a non-negative integer, got {seed!r}")
    s = _grid(length, dx)
    nyquist = 0.5 / dx
    if band is None:
        band = (0.01, min(10.0, nyquist))
    n_lo, n_hi = (_validation.positive("band", v) for v in band)
    if not n_lo < n_hi:
        raise ValueError(f"band: lower limit {n_lo} must be below upper limit {n_hi}")
    if n_hi > nyquist:
        raise ValueError(
            f"band: upper limit {n_hi} cycles/m is above the Nyquist frequency "
            f"{nyquist} cycles/m of dx = {dx} m"
        )
    # Generate over a period long enough to resolve the lowest band edge,
    # then keep the first `length` metres.
    n_gen = max(s.size, int(np.ceil(10.0 / n_lo / dx)))
    n_gen += n_gen % 2
    freqs = np.fft.rfftfreq(n_gen, d=dx)
    dn = freqs[1]
    in_band = (freqs >= n_lo) & (freqs <= n_hi)
    rng = np.random.default_rng(seed)
    amp = np.zeros_like(freqs)
    amp[in_band] = np.sqrt(2.0 * iso8608_psd(freqs[in_band], gd, w) * dn)
    label = road_class if gd_n0 is None else f"Gd(n0)={gd:.3g}"
    return Iso8608Plan(s, freqs, amp, n_gen, gd, w, label, rng)


def _checked_texture(texture):
    """``texture`` if it is None, a texture tile (``dx`` in m and finite
    ``heights`` in m) or a surface type's texture that each laser reads
    through its footprint (:class:`rpms.roads.surface.SurfaceTexture`), else
    TypeError."""
    if texture is None or hasattr(texture, "tile"):
        return texture
    if not (hasattr(texture, "dx") and hasattr(texture, "heights")):
        raise TypeError(f"texture: expected an rpms.roads.texture.Texture (dx, heights) or None, got {type(texture).__name__}")
    _validation.positive("texture.dx", texture.dx)
    _validation.vector("texture.heights", texture.heights, min_len=2)
    return texture


class Road:
    """Elevation profile (m) over distance (m), strictly increasing.

    Build one with :meth:`from_arrays`, :meth:`from_csv` or a generator
    (:meth:`iso8608`, :meth:`half_sine_bump`, :meth:`step`, :meth:`ramp`,
    :meth:`rectangular_obstacle`, :meth:`sine`, :meth:`flat`).
    """

    __slots__ = ("_distance", "_elevation", "name", "texture")

    def __init__(self, distance_m, elevation_m, *, name: str = "road", texture=None) -> None:
        d = _validation.vector("distance_m", distance_m, min_len=2)
        z = _validation.vector("elevation_m", elevation_m, min_len=2)
        if d.shape != z.shape:
            raise ValueError(
                f"elevation_m: length {z.size} does not match distance_m length {d.size}"
            )
        steps = np.diff(d)
        if np.any(steps <= 0):
            k = int(np.flatnonzero(steps <= 0)[0])
            raise ValueError(
                f"distance_m: must be strictly increasing; sample {k + 1} ({d[k + 1]} m) "
                f"does not follow sample {k} ({d[k]} m)"
            )
        self._distance = _validation.frozen(d)
        self._elevation = _validation.frozen(z)
        self.name = str(name)
        #: Surface macrotexture under the laser (:class:`rpms.roads.texture.Texture`,
        #: a periodic tile; None: smooth). Tyres bridge it, so the vehicle and
        #: the reference profile never see it; only the laser does.
        self.texture = _checked_texture(texture)

    def with_texture(self, texture) -> Road:
        """This road with the surface macrotexture ``texture`` (None: smooth)."""
        return Road(self._distance, self._elevation, name=self.name, texture=texture)

    def scaled_to_iri(self, iri_m_per_km: float, over_m: float | None = None) -> Road:
        """This road with its elevations scaled so that its IRI (ASTM E1926)
        over the first ``over_m`` metres (None: the whole road) is
        ``iri_m_per_km``: the IRI is linear in the profile's level, so one
        scale reaches it exactly, keeping the road's shape and spectrum
        slope (a certification site by its roughness)."""
        scale = self.iri_scale(iri_m_per_km, over_m)
        return Road(self._distance, self._elevation * scale, name=self.name, texture=self.texture)

    def iri_scale(self, iri_m_per_km: float, over_m: float | None = None) -> float:
        """The factor :meth:`scaled_to_iri` scales the elevations by."""
        from rpms.metrics.roughness import iri

        target = _validation.positive("iri_m_per_km", iri_m_per_km)
        n = self._distance.size
        if over_m is not None:
            n = int(np.searchsorted(self._distance, self._distance[0] + _validation.positive("over_m", over_m) + 1e-9))
        now = iri((self._distance[:n], self._elevation[:n])).iri
        if not now > 0:
            raise ValueError("iri_m_per_km: the road is flat, so no scale reaches an IRI")
        return target / now

    # ---------------------------------------------------------------- basics
    @property
    def distance(self) -> np.ndarray:
        """Sample distances, m (read-only)."""
        return self._distance

    @property
    def elevation(self) -> np.ndarray:
        """Elevation at each sample, m (read-only)."""
        return self._elevation

    @property
    def start(self) -> float:
        return float(self._distance[0])

    @property
    def end(self) -> float:
        return float(self._distance[-1])

    @property
    def length(self) -> float:
        """end - start, m."""
        return self.end - self.start

    def __len__(self) -> int:
        return self._distance.size

    def __repr__(self) -> str:
        return (
            f"Road(name={self.name!r}, length={self.length:.3f} m, samples={len(self)}, "
            f"rms={np.std(self._elevation) * 1e3:.3f} mm)"
        )

    def elevation_at(self, s) -> np.ndarray:
        """Elevation (m) at distances ``s`` (m) by linear interpolation."""
        s = np.asarray(s, dtype=float)
        tol = 1e-9 * max(1.0, abs(self.end))
        if np.any(~np.isfinite(s)) or np.any(s < self.start - tol) or np.any(s > self.end + tol):
            raise ValueError(
                f"s: distances must lie on the road [{self.start}, {self.end}] m"
            )
        return np.interp(s, self._distance, self._elevation)

    # ----------------------------------------------------------- from data
    @classmethod
    def from_arrays(cls, distance_m, elevation_m, *, name: str = "user profile") -> Road:
        """A road from distance (m) and elevation (m) arrays."""
        return cls(distance_m, elevation_m, name=name)

    @classmethod
    def from_csv(
        cls,
        path,
        *,
        distance_column: str | int = 0,
        elevation_column: str | int = 1,
        distance_unit: str | None = None,
        elevation_unit: str | None = None,
        delimiter: str = ",",
    ) -> Road:
        """A road from a CSV file with a header row, read by the one CSV
        reader of profiles (:func:`rpms.io.csv_columns.read_columns`).

        Parameters
        ----------
        path : str or Path
        distance_column, elevation_column : str or int
            Header cell, name or 0-based index.
        distance_unit, elevation_unit : str, optional
            Units (:data:`rpms.units.UNITS`: ``"m"``, ``"mm"``, ``"in"``,
            ``"ft"``; distance also ``"km"``, ``"mi"``) of a column whose
            header names none. The header's unit (``elevation_mm``,
            ``elevation [mm]``, ``elevation (mm)``) is used otherwise; a
            unit given that contradicts it is refused, naming both.
        delimiter : str

        Returns
        -------
        Road
            Distance and elevation in m, named after the file.
        """
        from rpms.io.csv_columns import read_columns

        for name, quantity, unit in (("distance_unit", "distance", distance_unit),
                                     ("elevation_unit", "elevation", elevation_unit)):
            if unit is not None:
                units.to_si(name, quantity, unit)
        d, z = read_columns(path, distance_column=distance_column, elevation_column=elevation_column,
                            distance_unit=distance_unit, elevation_unit=elevation_unit, delimiter=delimiter)
        return cls(d, z, name=Path(path).stem)

    def to_csv(self, path) -> None:
        """Writes ``distance_m,elevation_m`` with a header."""
        np.savetxt(
            path,
            np.column_stack([self._distance, self._elevation]),
            delimiter=",",
            header="distance_m,elevation_m",
            comments="",
            fmt="%.9g",
        )

    # ----------------------------------------------------------- generators
    @classmethod
    def flat(cls, length: float, *, dx: float = 0.01, height: float = 0.0) -> Road:
        """A level road at ``height`` m."""
        s = _grid(length, dx)
        return cls(s, np.full_like(s, _validation.finite("height", height)), name="flat")

    @classmethod
    def iso8608(
        cls,
        road_class: str | None = "C",
        *,
        length: float = 100.0,
        dx: float = 0.01,
        seed: int = 0,
        gd_n0: float | None = None,
        waviness: float = 2.0,
        band: tuple[float, float] | None = None,
    ) -> Road:
        """A random road after ISO 8608, reproducible from ``seed``.

        The displacement PSD is ``Gd(n) = Gd(n0) (n/n0)^-w`` (m^3) over the
        spatial-frequency ``band`` (cycles/m; default 0.01 to 10, i.e.
        wavelengths 100 m to 0.1 m, capped at the Nyquist frequency), with ``Gd(n0)`` the class's
        geometric mean (``ISO_8608_GD_N0``) or given as ``gd_n0``. The profile
        is a sum of cosines at harmonics of a generation length of at least
        ``10 / band[0]``, each with the amplitude its PSD share gives
        (``sqrt(2 Gd(n) dn)``) and a uniformly random phase: a Gaussian road
        whose one-sided PSD matches the target.
        """
        plan = iso8608_plan(road_class, length=length, dx=dx, seed=seed, gd_n0=gd_n0, waviness=waviness, band=band)
        z = plan.synthesise(plan.rng.uniform(0.0, 2.0 * np.pi, size=plan.freqs.size))
        return cls(plan.s, z, name=f"ISO 8608 {plan.label} (seed {seed})")

    @classmethod
    def sine(
        cls, wavelength: float, amplitude: float, *, length: float, dx: float = 0.01, phase: float = 0.0
    ) -> Road:
        """``amplitude * sin(2 pi s / wavelength + phase)``, m."""
        lam = _validation.positive("wavelength", wavelength)
        amp = _validation.finite("amplitude", amplitude)
        s = _grid(length, dx)
        z = amp * np.sin(2 * np.pi * s / lam + _validation.finite("phase", phase))
        return cls(s, z, name=f"sine {lam:g} m")

    @classmethod
    def half_sine_bump(
        cls, height: float, width: float, *, position: float, length: float, dx: float = 0.01
    ) -> Road:
        """A half-sine bump of ``height`` (m) and base ``width`` (m) starting at
        ``position`` (m) on a flat road."""
        h = _validation.finite("height", height)
        w = _validation.positive("width", width)
        p = _validation.non_negative("position", position)
        s = _grid(length, dx)
        _placed(s, p, w, "bump", "width")
        inside = (s >= p) & (s <= p + w)
        z = np.where(inside, h * np.sin(np.pi * np.clip((s - p) / w, 0.0, 1.0)), 0.0)
        return cls(s, z, name=f"half-sine bump {h * 1e3:g} mm x {w:g} m")

    @classmethod
    def step(cls, height: float, *, position: float, length: float, dx: float = 0.01) -> Road:
        """Level at 0 before ``position`` (m) and at ``height`` (m) from it on."""
        h = _validation.finite("height", height)
        p = _validation.non_negative("position", position)
        s = _grid(length, dx)
        _placed(s, p, 0.0, "step", None)
        return cls(s, np.where(s >= p, h, 0.0), name=f"step {h * 1e3:g} mm")

    @classmethod
    def ramp(
        cls, height: float, *, position: float, ramp_length: float, length: float, dx: float = 0.01
    ) -> Road:
        """A linear rise of ``height`` (m) over ``ramp_length`` (m) from ``position``."""
        h = _validation.finite("height", height)
        p = _validation.non_negative("position", position)
        r = _validation.positive("ramp_length", ramp_length)
        s = _grid(length, dx)
        _placed(s, p, r, "ramp", "ramp_length")
        return cls(s, h * np.clip((s - p) / r, 0.0, 1.0), name=f"ramp {h * 1e3:g} mm / {r:g} m")

    @classmethod
    def rectangular_obstacle(
        cls, height: float, width: float, *, position: float, length: float, dx: float = 0.01
    ) -> Road:
        """A rectangular cleat of ``height`` (m) and ``width`` (m) from ``position``
        (the seed's "metallic obstacle")."""
        h = _validation.finite("height", height)
        w = _validation.positive("width", width)
        p = _validation.non_negative("position", position)
        s = _grid(length, dx)
        _placed(s, p, w, "obstacle", "width")
        z = np.where((s >= p) & (s < p + w), h, 0.0)
        return cls(s, z, name=f"obstacle {h * 1e3:g} mm x {w:g} m")

    # -------------------------------------------------------------- analysis
    def psd(self, *, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One-sided displacement PSD, :func:`rpms.metrics.spectrum.psd`.

        Parameters
        ----------
        nperseg : int, optional
            Samples per Welch segment; by default
            :func:`rpms.metrics.spectrum.default_nperseg`.

        Returns
        -------
        n : numpy.ndarray
            Spatial frequency, cycles/m.
        gd : numpy.ndarray
            Displacement PSD, m^3; the same numbers :func:`rpms.classify`
            fits for this road and ``nperseg``.

        Raises ValueError for a non-uniform grid.
        """
        from rpms.metrics.spectrum import psd, uniform_step

        return psd(self._elevation, uniform_step(self._distance), nperseg=nperseg)

    def plot(self, ax=None):
        """Elevation (mm) over distance (m). Returns the figure."""
        from rpms.plotting import plot_road

        return plot_road(self, ax=ax)
