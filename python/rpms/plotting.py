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
    names = result.state_names
    axle, body = names[0], ("x3" if "x3" in names else "xs")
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
