"""Vehicle models: the 4-DOF half car, the 2-DOF quarter car and the 7-DOF
full car.

Parameters are SI (kg, kg m^2, N/m, N s/m, m). States are deviations from
static equilibrium on a flat road at height 0; gravity enters only the
reported tyre forces. The equations are those of ``docs/model.md`` section 2 (not
the seed paper's Eq. 4 and 5, which omit the lever arms).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import numpy as np
import scipy.linalg

from rpms import _validation
from rpms import _core
from rpms.units import KMH_PER_MPS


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
    #: Parameters used by rpms in Python only (not by the core model).
    _python_only: ClassVar[frozenset[str]] = frozenset({"cg_height"})
    #: The parameters that are lengths (m), the vehicle's geometry; the rest
    #: are its dynamics (masses, inertias, stiffnesses, damping).
    geometry: ClassVar[frozenset[str]] = frozenset()
    #: Switches passed to the core as booleans.
    _flags: ClassVar[frozenset[str]] = frozenset()
    #: The model's name in study files and on the command line.
    model_kind: ClassVar[str]
    #: The tracks it measures: ``(None,)`` for one, ``("left", "right")`` for two.
    tracks: ClassVar[tuple[str | None, ...]] = (None,)
    #: Wheel names, in the order of the road inputs (``wheel_lags``).
    wheel_names: ClassVar[tuple[str, ...]]
    #: The track each wheel runs in (an entry of :attr:`tracks`): a two-track
    #: road gives each wheel its own profile.
    wheel_tracks: ClassVar[tuple[str | None, ...]]
    #: The body's vertical degree of freedom at the CG, where the sensors ride
    #: (plus the pitch and roll lever arms of :meth:`sensor_lever_arm`).
    body_dof: ClassVar[str]
    #: The front (leading) axle's vertical degree of freedom.
    front_axle_dof: ClassVar[str]

    def __post_init__(self) -> None:
        params = {}
        for f in dataclasses.fields(self):
            if not f.init:
                continue
            value = getattr(self, f.name)
            if f.name in self._flags:
                if not isinstance(value, (bool, np.bool_)):
                    raise TypeError(f"{f.name}: expected True or False, got {value!r}")
                params[f.name] = bool(value)
                continue
            check = _validation.non_negative if f.name in self._non_negative else _validation.positive
            params[f.name] = check(f.name, value)
        core = {k: v for k, v in params.items() if k not in self._python_only}
        object.__setattr__(self, "_core_model", self._core_class(**core))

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
        return len(self.wheel_names)

    @property
    def is_linear(self) -> bool:
        """False when a nonlinear effect is on (see :attr:`nonlinear_effects`)."""
        return not self.nonlinear_effects

    @property
    def nonlinear_effects(self) -> tuple[str, ...]:
        """Names of the nonlinear effects switched on (none for the planar
        models, which are linear by construction)."""
        return ()

    @property
    def pitches(self) -> bool:
        """Whether the body pitches, so that a sensor off the CG moves with a
        lever arm."""
        return "theta" in self.dof_names

    @property
    def front_axle_position(self) -> float:
        """Front axle ahead of the CG, m (0 for a quarter car: one point)."""
        return float(getattr(self, "a", 0.0))

    def sensor_lever_arm(self, position: float | None = None) -> float:
        """The sensors' position ahead of the CG, m: ``position``, or above the
        front axle by default; 0 on a body that does not pitch, where every
        point moves alike."""
        if not self.pitches:
            return 0.0
        return self.front_axle_position if position is None else float(position)

    def sensor_point(self, position: float | None = None) -> tuple[np.ndarray, float]:
        """The body's height at the sensors as a row over the position states
        (m per state unit), and the sensors' lag behind the leading wheel, m,
        for the planar models (a full car also rolls)."""
        if self.model_kind not in ("half", "quarter"):
            raise TypeError(f"vehicle: the sensor point is defined for the planar models (HalfCar, QuarterCar), "
                            f"got {type(self).__name__}")
        names = self.state_names
        row = np.zeros(len(names) // 2)
        row[names.index(self.body_dof)] = 1.0
        lever = self.sensor_lever_arm(position)
        if self.pitches:
            row[names.index("theta")] = lever
        return row, self.front_axle_position - lever

    @property
    def track_laterals(self) -> tuple[float, ...]:
        """Default lateral position of each track's measuring point, m, left
        positive, in the order of :attr:`tracks`: above the front wheels'
        paths; 0 for the planar models, which have one point."""
        return (0.0,)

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
        f = _validation.vector("frequency_hz", np.atleast_1d(frequency_hz))
        A, B, E = self.state_space()
        jw = 2j * np.pi * f
        eye = np.eye(A.shape[0])
        s = jw[:, None, None]
        h = np.linalg.solve(s * eye - A, B + s * E)
        if speed_kmh is None:
            return h
        v = _validation.positive("speed_kmh", speed_kmh) / KMH_PER_MPS
        delays = np.exp(-jw[:, None] * self.wheel_lags[None, :] / v)
        return np.einsum("fsu,fu->fs", h, delays)


@dataclass(frozen=True)
class HalfCar(_LinearVehicle):
    """The 4-DOF half car of ``docs/model.md`` section 2.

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
    #: CG height above the road, m (not in the paper; assumed). Used only
    #: under varying speed: braking pitches the body through ``m3 a_x h``.
    cg_height: float = 0.55

    _core_class: ClassVar[type] = _core.HalfCar
    model_kind: ClassVar[str] = "half"
    wheel_names: ClassVar[tuple[str, ...]] = ("front", "rear")
    wheel_tracks: ClassVar[tuple[str | None, ...]] = (None, None)
    body_dof: ClassVar[str] = "x3"
    front_axle_dof: ClassVar[str] = "x1"
    _non_negative: ClassVar[frozenset[str]] = frozenset({"cf1", "cr1", "cf2", "cr2", "cg_height"})
    geometry: ClassVar[frozenset[str]] = frozenset({"a", "b", "cg_height"})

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
    model_kind: ClassVar[str] = "quarter"
    wheel_names: ClassVar[tuple[str, ...]] = ("wheel",)
    wheel_tracks: ClassVar[tuple[str | None, ...]] = (None,)
    body_dof: ClassVar[str] = "xs"
    front_axle_dof: ClassVar[str] = "xu"
    _non_negative: ClassVar[frozenset[str]] = frozenset({"cs", "ct"})

    @classmethod
    def paper_front(cls) -> QuarterCar:
        """Front corner of the paper's half car."""
        return cls()

    @classmethod
    def paper(cls) -> QuarterCar:
        """The preset of the command line and study files: the front corner
        (:meth:`paper_front`), where the sensors ride."""
        return cls.paper_front()

    @classmethod
    def paper_rear(cls) -> QuarterCar:
        """Rear corner of the paper's half car."""
        car = HalfCar.paper()
        return cls(ms=car.m3 * car.a / car.wheelbase, mu=car.m2, ks=car.kr2, cs=car.cr2, kt=car.kr1, ct=car.cr1)


@dataclass(frozen=True)
class FullCar(_LinearVehicle):
    """The 7-DOF full car: body bounce ``zs``, pitch ``theta`` (nose-up) and
    roll ``phi`` (left side up); unsprung masses ``z_fl, z_fr, z_rl, z_rr``;
    and their rates. Per-wheel parameters are for one wheel.

    The defaults (``FullCar.paper()``) derive from the seed paper's half car:
    the same body (1200 kg, pitch inertia 2100 kg m^2, a = 0.847 m, b = 1.513
    m), each axle's unsprung mass, tyre and suspension split equally between
    its two wheels, so that on equal left and right tracks it bounces and
    pitches exactly as the half car. The paper gives no roll data; the roll
    inertia (450 kg m^2), track widths (1.45 m) and CG height (0.55 m) are
    typical values for a 1200 kg car, assumed.

    Nonlinear effects, off by default: ``lift_off`` (a tyre pushes but never
    pulls; the wheel leaves the road while it would pull), bump and rebound
    stops (extra stiffness beyond a gap from the static position), and a
    progressive damper (force ``c v (1 + damper_quadratic |v|)``). With any
    of them on, only ``method="rk4"`` applies; :meth:`state_space` and the
    modes describe the linear part.
    """

    ms: float = 1200.0  #: sprung mass, kg
    i_pitch: float = 2100.0  #: pitch inertia about the CG, kg m^2
    i_roll: float = 450.0  #: roll inertia about the CG, kg m^2 (assumed)
    a: float = 0.847  #: CG to front axle, m
    b: float = 1.513  #: CG to rear axle, m
    track_front: float = 1.45  #: front track width, m (assumed)
    track_rear: float = 1.45  #: rear track width, m (assumed)
    mu_front: float = 31.1  #: unsprung mass per front wheel, kg
    mu_rear: float = 30.0  #: unsprung mass per rear wheel, kg
    kt_front: float = 67_000.0  #: tyre stiffness per front wheel, N/m
    ct_front: float = 350.0  #: tyre damping per front wheel, N s/m
    kt_rear: float = 67_000.0  #: tyre stiffness per rear wheel, N/m
    ct_rear: float = 350.0  #: tyre damping per rear wheel, N s/m
    ks_front: float = 14_000.0  #: suspension stiffness per front wheel, N/m
    cs_front: float = 1250.0  #: suspension damping per front wheel, N s/m
    ks_rear: float = 10_500.0  #: suspension stiffness per rear wheel, N/m
    cs_rear: float = 1000.0  #: suspension damping per rear wheel, N s/m
    arb_front: float = 0.0  #: front anti-roll bar as a wheel rate, N/m
    arb_rear: float = 0.0  #: rear anti-roll bar as a wheel rate, N/m
    cg_height: float = 0.55  #: CG height, m (assumed; varying speed only)
    lift_off: bool = False  #: tyres cannot pull
    bump_gap: float = 0.0  #: compression before the bump stop, m
    bump_stiffness: float = 0.0  #: bump stop stiffness, N/m (0: none)
    rebound_gap: float = 0.0  #: extension before the rebound stop, m
    rebound_stiffness: float = 0.0  #: rebound stop stiffness, N/m (0: none)
    damper_quadratic: float = 0.0  #: progressive damper term, s/m (0: linear)

    _core_class: ClassVar[type] = _core.FullCar
    model_kind: ClassVar[str] = "full"
    tracks: ClassVar[tuple[str | None, ...]] = ("left", "right")
    wheel_names: ClassVar[tuple[str, ...]] = ("fl", "fr", "rl", "rr")
    wheel_tracks: ClassVar[tuple[str | None, ...]] = ("left", "right", "left", "right")
    body_dof: ClassVar[str] = "zs"
    front_axle_dof: ClassVar[str] = "z_fl"
    _non_negative: ClassVar[frozenset[str]] = frozenset(
        {"ct_front", "ct_rear", "cs_front", "cs_rear", "arb_front", "arb_rear", "cg_height", "bump_gap",
         "bump_stiffness", "rebound_gap", "rebound_stiffness", "damper_quadratic"}
    )
    _flags: ClassVar[frozenset[str]] = frozenset({"lift_off"})
    geometry: ClassVar[frozenset[str]] = frozenset(
        {"a", "b", "track_front", "track_rear", "cg_height", "bump_gap", "rebound_gap"})
    #: The parameters that switch a nonlinear effect on when true or non-zero
    #: (a stop's gap means nothing without its stiffness).
    _switches: ClassVar[dict[str, object]] = {
        "lift_off": False, "bump_stiffness": 0.0, "rebound_stiffness": 0.0, "damper_quadratic": 0.0
    }

    @classmethod
    def paper(cls) -> FullCar:
        """The preset derived from the paper's half car (see the class)."""
        return cls()

    @classmethod
    def from_half_car(cls, half: HalfCar, **changes) -> FullCar:
        """The full car whose axles are ``half``'s, split equally between
        their wheels; other parameters default or from ``changes``."""
        derived = dict(
            ms=half.m3, i_pitch=half.i_pitch, a=half.a, b=half.b, mu_front=half.m1 / 2, mu_rear=half.m2 / 2,
            kt_front=half.kf1 / 2, ct_front=half.cf1 / 2, kt_rear=half.kr1 / 2, ct_rear=half.cr1 / 2,
            ks_front=half.kf2 / 2, cs_front=half.cf2 / 2, ks_rear=half.kr2 / 2, cs_rear=half.cr2 / 2,
            cg_height=half.cg_height,
        )
        derived.update(changes)
        return cls(**derived)

    @property
    def wheelbase(self) -> float:
        """a + b, m."""
        return self.a + self.b

    @property
    def nonlinear_effects(self) -> tuple[str, ...]:
        """The parameters that switch a nonlinear effect on (see the class)."""
        return tuple(n for n, off in self._switches.items() if getattr(self, n) != off)

    @property
    def track_laterals(self) -> tuple[float, ...]:
        half = 0.5 * self.track_front
        return (half, -half)

    def linear_part(self) -> FullCar:
        """This car with every nonlinear effect off."""
        return self.replace(**self._switches)

    def state_space(self) -> StateSpace:
        """Of the linear part (the nonlinear effects vanish at equilibrium)."""
        model = self._core_model if self.is_linear else self.linear_part()._core_model
        return StateSpace(*_core.linear_system(model))

    def max_stable_step(self) -> float:
        """Largest fixed RK4 step (s) stable for every mode of the linear
        part."""
        model = self._core_model if self.is_linear else self.linear_part()._core_model
        return _core.max_stable_step(model)


Vehicle = HalfCar | QuarterCar | FullCar


#: The vehicle models by :attr:`model_kind` (study files, command line).
MODELS: dict[str, type] = {cls.model_kind: cls for cls in (HalfCar, QuarterCar, FullCar)}
