"""Vehicle models: the 4-DOF half car and the 2-DOF quarter car.

Parameters are SI (kg, kg m^2, N/m, N s/m, m). States are deviations from
static equilibrium on a flat road at height 0; gravity enters only the
reported tyre forces. The equations are those of DESIGN.md section 2 (not
the seed paper's Eq. 4 and 5, which omit the lever arms).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import numpy as np
import scipy.linalg

from . import _checks, _core


class Modes(NamedTuple):
    """Modes of a linear model, ascending in natural frequency.

    Each mode is an eigenvalue pair ``lambda, conj(lambda)`` of the state
    matrix ``A``.
    """

    #: ``|lambda| / 2 pi``, Hz.
    frequency_hz: np.ndarray
    #: ``-Re(lambda) / |lambda|``.
    damping_ratio: np.ndarray
    #: ``Im(lambda) / 2 pi``, Hz (0 for an overdamped pair).
    damped_frequency_hz: np.ndarray
    #: Complex mode shapes, one column per mode, rows the degrees of freedom
    #: (positions only), scaled so the largest entry is 1.
    shapes: np.ndarray


class SecondOrderMatrices(NamedTuple):
    """``M q'' + C q' + K q = Ky y + Cy y'``: SI units."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    Ky: np.ndarray
    Cy: np.ndarray


class StateSpace(NamedTuple):
    """``x' = A x + B y + E y'`` with ``x = [q, q']``."""

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray


@dataclass(frozen=True)
class _LinearVehicle:
    """Shared behaviour of the linear vehicle models."""

    _core_model: object = field(init=False, repr=False, compare=False)
    _core_class: ClassVar[type]
    _non_negative: ClassVar[frozenset[str]]

    def __post_init__(self) -> None:
        params = {}
        for f in dataclasses.fields(self):
            if not f.init:
                continue
            check = _checks.non_negative if f.name in self._non_negative else _checks.positive
            params[f.name] = check(f.name, getattr(self, f.name))
        object.__setattr__(self, "_core_model", self._core_class(**params))

    def replace(self, **changes: float):
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def parameters(self) -> dict[str, float]:
        """Parameters by name, SI units."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}

    @property
    def wheel_lags(self) -> np.ndarray:
        """Distance of each wheel behind the leading one, m."""
        return np.array(_core.layout(self._core_model)[0])

    @property
    def n_wheels(self) -> int:
        return len(self.wheel_lags)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(_core.layout(self._core_model)[1])

    @property
    def dof_names(self) -> tuple[str, ...]:
        names = self.state_names
        return names[: len(names) // 2]

    def matrices(self) -> SecondOrderMatrices:
        """Mass, damping, stiffness and road-input matrices."""
        return SecondOrderMatrices(*_core.second_order(self._core_model))

    def state_space(self) -> StateSpace:
        return StateSpace(*_core.linear_system(self._core_model))

    def natural_frequencies(self) -> Modes:
        """Natural frequencies, damping ratios, damped frequencies and mode
        shapes from the eigenvalues of the state matrix."""
        A = self.state_space().A
        lam, vec = np.linalg.eig(A)
        dof = A.shape[0] // 2
        upper = lam.imag > 0
        lam_u, vec_u = lam[upper], vec[:dof, upper]
        wn = np.abs(lam_u)
        order = np.argsort(wn)
        shapes = vec_u[:, order]
        shapes = shapes / shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
        return Modes(
            frequency_hz=wn[order] / (2 * np.pi),
            damping_ratio=-lam_u.real[order] / wn[order],
            damped_frequency_hz=lam_u.imag[order] / (2 * np.pi),
            shapes=shapes,
        )

    def undamped_frequencies(self) -> np.ndarray:
        """Natural frequencies with all damping removed, Hz, ascending."""
        m = self.matrices()
        return np.sqrt(scipy.linalg.eigh(m.K, m.M, eigvals_only=True)) / (2 * np.pi)

    def max_stable_step(self) -> float:
        """Largest fixed RK4 step (s) that is stable for every mode."""
        return _core.max_stable_step(self._core_model)

    def frequency_response(self, frequency_hz, speed_kmh: float | None = None) -> np.ndarray:
        """Steady-state complex response of every state to a sine road.

        Without ``speed_kmh``: shape ``(n_freq, n_states, n_wheels)``, the
        response to a unit sine under each wheel alone. With it: shape
        ``(n_freq, n_states)``, the response to one unit sine road that each
        wheel meets ``lag / v`` later, phase referred to the leading wheel.
        """
        f = _checks.vector("frequency_hz", np.atleast_1d(frequency_hz))
        A, B, E = self.state_space()
        jw = 2j * np.pi * f
        eye = np.eye(A.shape[0])
        h = np.stack([np.linalg.solve(s * eye - A, B + s * E) for s in jw])
        if speed_kmh is None:
            return h
        v = _checks.positive("speed_kmh", speed_kmh) / 3.6
        delays = np.exp(-jw[:, None] * self.wheel_lags[None, :] / v)
        return np.einsum("fsu,fu->fs", h, delays)


@dataclass(frozen=True)
class HalfCar(_LinearVehicle):
    """The 4-DOF half car of DESIGN.md section 2.

    States ``x1, x2, x3, theta`` (front axle, rear axle, body at the CG in m;
    pitch in rad, positive nose-up) and their rates. Defaults are the seed
    paper's car (its Table 3, after Paulo et al. 2001); ``HalfCar.paper()``
    names that preset.
    """

    m1: float = 62.2  #: front unsprung mass, kg
    m2: float = 60.0  #: rear unsprung mass, kg
    m3: float = 1200.0  #: sprung mass, kg
    i_pitch: float = 2100.0  #: body pitch inertia about the CG, kg m^2
    kf1: float = 134_000.0  #: front tyre stiffness, N/m
    cf1: float = 700.0  #: front tyre damping, N s/m
    kr1: float = 134_000.0  #: rear tyre stiffness, N/m
    cr1: float = 700.0  #: rear tyre damping, N s/m
    kf2: float = 28_000.0  #: front suspension stiffness, N/m
    cf2: float = 2500.0  #: front suspension damping, N s/m
    kr2: float = 21_000.0  #: rear suspension stiffness, N/m
    cr2: float = 2000.0  #: rear suspension damping, N s/m
    a: float = 0.847  #: CG to front axle, m
    b: float = 1.513  #: CG to rear axle, m

    _core_class: ClassVar[type] = _core.HalfCar
    _non_negative: ClassVar[frozenset[str]] = frozenset({"cf1", "cr1", "cf2", "cr2"})

    @classmethod
    def paper(cls) -> HalfCar:
        """The seed paper's car (Table 3)."""
        return cls()

    @property
    def wheelbase(self) -> float:
        """a + b, m."""
        return self.a + self.b


@dataclass(frozen=True)
class QuarterCar(_LinearVehicle):
    """The 2-DOF quarter car: states ``xu, xs`` (axle and body, m) and rates.

    Defaults are the front corner of the paper's car (``paper_front()``):
    the body's share over the front axle by the lever rule.
    """

    ms: float = 1200.0 * 1.513 / 2.36  #: sprung mass of the corner, kg
    mu: float = 62.2  #: unsprung mass, kg
    ks: float = 28_000.0  #: suspension stiffness, N/m
    cs: float = 2500.0  #: suspension damping, N s/m
    kt: float = 134_000.0  #: tyre stiffness, N/m
    ct: float = 700.0  #: tyre damping, N s/m

    _core_class: ClassVar[type] = _core.QuarterCar
    _non_negative: ClassVar[frozenset[str]] = frozenset({"cs", "ct"})

    @classmethod
    def paper_front(cls) -> QuarterCar:
        """Front corner of the paper's half car."""
        return cls()

    @classmethod
    def paper_rear(cls) -> QuarterCar:
        """Rear corner of the paper's half car."""
        car = HalfCar.paper()
        return cls(ms=car.m3 * car.a / car.wheelbase, mu=car.m2, ks=car.kr2, cs=car.cr2, kt=car.kr1, ct=car.cr1)


Vehicle = HalfCar | QuarterCar
