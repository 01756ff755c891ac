"""Figures. Every function takes ``ax=None`` (or ``fig=None``), draws, and
returns the matplotlib figure; none calls ``show()``. Save with
``fig.savefig(path)``."""

from __future__ import annotations

import numpy as np


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(9, 4), layout="constrained")
        return fig, ax
    return ax.figure, ax


def plot_road(road, ax=None):
    """Road elevation (mm) over distance (m)."""
    fig, ax = _axes(ax)
    ax.plot(road.distance, road.elevation * 1e3, lw=0.8, label=road.name)
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("elevation (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return fig


def plot_simulation(result, ax=None, *, x: str = "distance"):
    """Road under the front wheel, front axle and body (mm) of one run."""
    if x not in ("distance", "time"):
        raise ValueError(f"x: expected 'distance' or 'time', got {x!r}")
    fig, ax = _axes(ax)
    xs = result.distance if x == "distance" else result.t
    body, axle = result.vehicle.body_dof, result.vehicle.front_axle_dof
    ax.plot(xs, result.front_road * 1e3, lw=0.8, color="0.5", label="road under front wheel")
    ax.plot(xs, result.state(axle) * 1e3, lw=0.8, label=f"front axle ({axle})")
    ax.plot(xs, result.state(body) * 1e3, lw=1.2, label=f"body ({body})")
    ax.set_xlabel("distance travelled (m)" if x == "distance" else "time (s)")
    ax.set_ylabel("vertical displacement (mm)")
    ax.set_title(f"{result.road.name} at {result.speed_kmh:g} km/h ({result.method})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_response(result, fig=None):
    """Three panels over distance: displacements, body pitch and accelerations,
    tyre forces. Returns the figure."""
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(10, 9), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    plot_simulation(result, ax=axes[0])
    s = result.distance
    dof = result.vehicle.dof_names
    for i, name in enumerate(dof):
        if name == "theta":
            continue
        axes[1].plot(s, result.accelerations[:, i], lw=0.7, label=f"{name} acceleration")
    axes[1].set_ylabel("acceleration (m/s²)")
    if "theta" in dof:
        twin = axes[1].twinx()
        twin.plot(s, np.degrees(result.state("theta")), color="k", lw=1.0, label="pitch")
        twin.set_ylabel("pitch (deg)")
        twin.legend(loc="upper right", fontsize="small")
    axes[1].legend(loc="upper left", fontsize="small")
    axes[1].grid(True, alpha=0.3)
    labels = ("front", "rear") if result.tyre_forces.shape[1] == 2 else ("wheel",)
    for i, lab in enumerate(labels):
        axes[2].plot(s, result.tyre_forces[:, i] / 1e3, lw=0.8, label=f"{lab} tyre")
    axes[2].axhline(0.0, color="r", lw=0.8, ls="--")
    axes[2].set_ylabel("tyre force (kN)")
    axes[2].set_xlabel("distance travelled (m)")
    axes[2].legend(loc="best", fontsize="small")
    axes[2].grid(True, alpha=0.3)
    return fig


# ------------------------------------------------------- measuring system
def _mm(ax, xlabel):
    ax.set_xlabel(xlabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def plot_profiles(measurements, ax=None, *, x: str = "distance"):
    """Reference and measured profiles (mm) of runs at several speeds, over
    distance (m) or time (s): the seed's Figures 9 and 10."""
    if x not in ("distance", "time"):
        raise ValueError(f"x: expected 'distance' or 'time', got {x!r}")
    fig, ax = _axes(ax)
    first = measurements[0]
    if x == "distance":
        ax.plot(first.reference.distance, first.reference.elevation * 1e3, color="k", lw=1.6, label="reference (true, filtered)")
    for m in measurements:
        xs = m.measured.distance if x == "distance" else m.measured.distance / (m.speed_kmh / 3.6)
        if x == "time":
            ax.plot(m.reference.distance / (m.speed_kmh / 3.6), m.reference.elevation * 1e3, color="k", lw=1.4)
        ax.plot(xs, m.measured.elevation * 1e3, lw=0.9, ls="--", label=f"measured, {m.speed_kmh:g} km/h")
    ax.set_ylabel("profile (mm)")
    _mm(ax, "distance (m)" if x == "distance" else "time (s)")
    return fig


def plot_error(measurements, ax=None):
    """Measured minus reference (mm) over distance (m): the seed's Figure 10."""
    from .analysis import common

    fig, ax = _axes(ax)
    for m in measurements:
        s, a, b = common(m.measured, m.reference)
        ax.plot(s, (a - b) * 1e3, lw=0.8, label=f"{m.speed_kmh:g} km/h")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("error (mm)")
    _mm(ax, "distance (m)")
    return fig


def plot_psd(measurement, ax=None):
    """Displacement PSD (m^3, Welch) of measured and reference against
    wavelength (m): the frequency-domain view of the seed's Figure 11."""
    from .analysis import profile_psd

    fig, ax = _axes(ax)
    for prof, label, style in ((measurement.reference, "reference", "-"), (measurement.measured, "measured", "--")):
        n, g = profile_psd(prof)
        keep = n > 0
        ax.loglog(1.0 / n[keep], g[keep], ls=style, label=f"{label}, {measurement.speed_kmh:g} km/h")
    ax.invert_xaxis()
    ax.set_ylabel("PSD (m³/(cycle/m))")
    _mm(ax, "wavelength (m)")
    return fig


def plot_transfer(measurement, fig=None):
    """Gain, phase and coherence of measured over reference against
    wavelength (m). Returns the figure."""
    import matplotlib.pyplot as plt

    from .analysis import transfer_function

    if fig is None:
        fig = plt.figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    tf = transfer_function(measurement.measured, measurement.reference)
    # Where the road has (almost) no content the ratio is noise: not drawn.
    keep = (tf.frequency > 0) & (tf.reference_psd > 1e-6 * tf.reference_psd.max())
    lam = tf.wavelength[keep]
    axes[0].semilogx(lam, tf.gain[keep])
    axes[0].set_ylabel("gain (-)")
    axes[1].semilogx(lam, tf.phase_deg[keep])
    axes[1].set_ylabel("phase (deg)")
    axes[2].semilogx(lam, tf.coherence[keep])
    axes[2].set_ylabel("coherence (-)")
    axes[2].set_xlabel("wavelength (m)")
    axes[0].set_title(f"measured / reference at {measurement.speed_kmh:g} km/h")
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
    axes[2].invert_xaxis()
    return fig


def plot_speed_metric(summary, metric: str, ax=None, *, paper: dict | None = None, label: str | None = None):
    """A metric's median and 5-95 % band over speed from a study summary
    table (the seed's Figures 12 and 13), with the paper's values if given."""
    fig, ax = _axes(ax)
    v = summary["speed_kmh"]
    ax.plot(v, summary[metric], "o-", label=f"rpms median ({label or metric})")
    lo, hi = f"{metric}_p5", f"{metric}_p95"
    if lo in summary and hi in summary:
        ax.fill_between(v, summary[lo], summary[hi], alpha=0.25, label="rpms 5-95 %")
    if paper:
        ax.plot(list(paper), list(paper.values()), "s--", color="r", label="seed paper")
    ax.set_ylabel(label or metric)
    _mm(ax, "speed (km/h)")
    return fig


# ------------------------------------------------------------- studies
def plot_study_bands(summary, metric: str = "rms_error_mm", ax=None, *, label: str | None = None):
    """Median and 5-95 % band of a metric against speed, one line per
    vehicle and road, from :func:`rpms.study.summarize` (constant-speed
    cases; varying-speed ones are in the table)."""
    fig, ax = _axes(ax)
    if "speed_profile" in summary.columns:
        summary = summary[summary.speed_profile == ""]
    for (veh, road), g in summary.groupby(["vehicle", "road"], sort=False):
        g = g.sort_values("speed_kmh")
        line, = ax.plot(g.speed_kmh, g[f"{metric}_p50"], "o-", label=f"{veh}, road {road}: median")
        ax.fill_between(g.speed_kmh, g[f"{metric}_p5"], g[f"{metric}_p95"], color=line.get_color(), alpha=0.2)
    ax.set_ylabel(label or metric)
    ax.set_title("median and 5-95 % of the runs")
    _mm(ax, "speed (km/h)")
    return fig


def plot_sensitivity(indices, ax=None, *, index: str = "S1"):
    """Sensitivity index of each sensor-error term per case (bars, with the
    bootstrap half-width), from :func:`rpms.study.sensitivity`."""
    fig, ax = _axes(ax)
    cases = indices[["vehicle", "road", "speed_kmh"]].drop_duplicates()
    terms = list(dict.fromkeys(indices.term))
    width = 0.8 / max(len(cases), 1)
    x = np.arange(len(terms))
    for i, (_, c) in enumerate(cases.iterrows()):
        g = indices[(indices.vehicle == c.vehicle) & (indices.road == c.road) & (indices.speed_kmh == c.speed_kmh)]
        g = g.set_index("term").reindex(terms)
        ax.bar(x + i * width, g[index], width, yerr=g[f"{index}_conf"], capsize=2,
               label=f"{c.vehicle}, {c.road}, {c.speed_kmh:g} km/h")
    ax.set_xticks(x + 0.4 - width / 2, terms, rotation=20, ha="right")
    ax.set_ylabel(f"{index} of {indices.metric.iloc[0]}")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_iri(result, ax=None, *, reference=None):
    """IRI per segment (m/km) as steps over distance (m), with the whole
    profile's value; ``reference`` (another :class:`rpms.iri.IriResult`, e.g.
    of the true road) is drawn beside it."""
    fig, ax = _axes(ax)
    for r, style in ((result, "-"), (reference, "--")):
        if r is None:
            continue
        edges = np.append(r.segment_start, r.segment_end[-1])
        values = np.append(r.segment_iri, r.segment_iri[-1])
        line = ax.step(edges, values, where="post", ls=style, label=f"{r.name}: {r.iri:.3f} m/km overall")[0]
        ax.axhline(r.iri, color=line.get_color(), lw=0.6, ls=":")
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("IRI (m/km)")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig
