"""How closely a golden file's figures must come back on this host.

The goldens in ``tests/data`` were written on a host with AVX-512, where
numpy computes float64 powers, exponentials, logarithms and trigonometric
functions with its own AVX-512 kernels (SVML) and not with the C library
(numpy issues 23289 and 23523). scipy's filter design and rpms's road
generators call them, so on a host without AVX-512 the inputs of a run
differ in their last bits, and every figure with them. On a host like the
writer's the figures must come back bit for bit; on another, to
:data:`OTHER_HOST_RTOL` and :data:`OTHER_HOST_ATOL`.
"""

from numpy._core._multiarray_umath import __cpu_features__

#: Whether numpy takes the same kernels here as on the host that wrote the
#: goldens.
SAME_KERNELS_AS_WRITER = bool(__cpu_features__.get("AVX512_SKX"))

#: Tolerances elsewhere, relative and absolute, the absolute one in the
#: figure's own unit (mm or %: every golden figure is one or the other).
#: Measured on an AVX2 host: differences up to 4e-13 relative on the scale
#: of the inputs (a reference profile's RMS), and up to 5e-11 mm or
#: percentage points on every figure, up to 1e-9 relative on small
#: differences of two nearly equal profiles (a run's RMS error of 0.02 mm,
#: the spread of IRIs that agree to 0.001 %); any change to a model, a
#: filter or a protocol moves them by far more.
OTHER_HOST_RTOL = 1e-10
OTHER_HOST_ATOL = 1e-9
