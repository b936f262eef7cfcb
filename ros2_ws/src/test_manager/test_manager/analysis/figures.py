"""The campaign figures, in the style of the paper's (headless, matplotlib Agg).

- :func:`robustness_curve`: a 1-parameter case, one requirement: GP mean,
  the band mean ± n_conf·std, the observations, the zero line and, when
  given, the ground truth (Figs. 10, 11, 13).
- :func:`robustness_surface`: a 2-parameter case: the GP mean as a heat map
  with the observations and the mean's zero contour (Fig. 15).
- :func:`robustness_slices`: a case with more than two parameters: for every
  pair of parameters, the GP mean and its lower confidence bound as heat
  maps over that pair, the other parameters held at the worst point found;
  :func:`model_slices` the same for a case without a grid (chosen pairs, a
  GP's predictions).
- :func:`time_lapse`: a run's tracks in NED (east to the right, north up,
  equal aspect) with time-labelled markers, and the online robustness of
  every requirement against time beside it (Fig. 18).
- :func:`validation`: histogram of normalised errors against N(0, 1) and
  the normal probability plot (Figs. 19, 20).
- :func:`violation_map`: a stochastic case, one requirement: the violation
  probability's estimate and upper bound over the parameters with p, and
  the runs spent at each grid point (1 or 2 parameters).

Figures are built with the object-oriented API (``matplotlib.figure.Figure``
and the Agg canvas), never ``pyplot``: no display, no global figure state,
so they can be drawn from any thread or process. :func:`png_bytes` renders
one to PNG.
"""
from __future__ import annotations

import io
import textwrap
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm, TwoSlopeNorm
from matplotlib.figure import Figure
from scipy import stats
from vessel_sim.chart_drawing import draw_static_obstacles
from vessel_sim.core import PerceivedInput

from ..search.case import CaseDefinition
from ..search.validation import NormalizedErrors
from ..search.verifier import Verdict, VerifierState
from .replay import TimeLapse

DPI = 110
# Normalised robustness lies in [-1, 1]; the confidence band may reach beyond.
_ROBUSTNESS_LIMITS = (-1.5, 1.5)
_FALSIFIED_COLOUR = "tab:red"
# Time-lapse marker spacing [s]: the smallest of these giving at most ~8 markers.
_MARKER_SPACINGS = (5.0, 10.0, 15.0, 20.0, 30.0, 60.0, 90.0, 120.0, 180.0, 300.0, 600.0, 1200.0)
_MAX_MARKERS = 8
# Perceived tracks: dark colours apart from the vessels' C0-C9 lines.
_TRACK_COLOURS = ("black", "tab:brown", "tab:purple", "tab:olive", "tab:gray")


class FigureError(ValueError):
    """A figure was asked for data it cannot show (wrong number of parameters, shapes)."""


def png_bytes(figure: Figure, *, dpi: int = DPI) -> bytes:
    """``figure`` rendered as PNG at ``dpi``."""
    buffer = io.BytesIO()
    FigureCanvasAgg(figure)  # attaches itself to the figure: Agg, whatever the default backend
    figure.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def verdict_title(state: VerifierState) -> str:
    """``case / requirement: VERDICT after n simulations`` (``so far`` while RUNNING)."""
    count = f"{state.n_obs} simulation{'s' if state.n_obs != 1 else ''}"
    if state.verdict is Verdict.RUNNING:
        return f"{state.case} / {state.requirement}: RUNNING, {count} so far"
    return f"{state.case} / {state.requirement}: {state.verdict.name} after {count}"


def _axis_label(case: CaseDefinition, axis: int) -> str:
    parameter = case.parameters[axis]
    return f"{parameter.name} [{parameter.unit}]"


def _points(state: VerifierState, case: CaseDefinition, which: str) -> np.ndarray:
    """Observed (``which="observations"``) or excluded points, (n, k) [units]."""
    items = state.observations if which == "observations" else state.excluded
    return np.array([[item.point[name] for name in case.names] for item in items],
                    dtype=float).reshape(len(items), len(case.names))


def robustness_curve(state: VerifierState, case: CaseDefinition, n_conf: float, *,
                     reference: np.ndarray | None = None) -> Figure:
    """GP robustness over a 1-parameter case (paper Figs. 10, 11, 13).

    ``state`` is the requirement's verifier state (mean and std on the grid
    [-]); ``n_conf`` the std multiple of the verification bound;
    ``reference`` an optional ground truth on the same grid [-] (NaN where
    unknown).
    """
    if len(case.parameters) != 1:
        raise FigureError(f"a robustness curve needs a 1-parameter case; {case.name!r} has "
                          f"{len(case.parameters)} parameters")
    x = case.grid[:, 0]
    figure = Figure(figsize=(8.0, 4.5))
    ax = figure.add_subplot()
    ax.fill_between(x, state.mean - n_conf * state.std, state.mean + n_conf * state.std,
                    color="tab:blue", alpha=0.18, linewidth=0,
                    label=f"mean ± {n_conf:g}·std")
    ax.plot(x, state.mean, color="tab:blue", linewidth=1.6, label="GP mean")
    if reference is not None:
        ax.plot(x, reference, color="0.35", linewidth=1.0, linestyle=":",
                label="ground truth")
    observed = _points(state, case, "observations")
    ax.plot(observed[:, 0], [o.robustness for o in state.observations], "o", color="black",
            markersize=4, label=f"observations ({state.n_obs})")
    excluded = _points(state, case, "excluded")
    if excluded.size:
        ax.plot(excluded[:, 0], np.zeros(len(excluded)), "x", color="tab:orange",
                markersize=7, label=f"excluded (invalid runs, {len(excluded)})")
    if state.counterexample is not None:
        ax.plot([state.counterexample.point[case.names[0]]], [state.counterexample.robustness],
                "*", color=_FALSIFIED_COLOUR, markersize=14, label="counterexample")
    ax.axhline(0.0, color="black", linewidth=0.8, linestyle="--")
    parameter = case.parameters[0]
    pad = 0.02 * (parameter.high - parameter.low)  # keeps markers at the ends visible
    ax.set_xlim(parameter.low - pad, parameter.high + pad)
    ax.set_ylim(*_ROBUSTNESS_LIMITS)
    ax.set_xlabel(_axis_label(case, 0))
    ax.set_ylabel("robustness ρ [-]")
    lcb = "n/a" if np.isnan(state.min_lcb) else f"{state.min_lcb:+.3f}"
    ax.set_title(f"{verdict_title(state)}  (min LCB {lcb})", fontsize=11)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left", fontsize=8, ncol=2, framealpha=0.9)
    figure.tight_layout()
    return figure


def robustness_surface(state: VerifierState, case: CaseDefinition) -> Figure:
    """GP mean robustness over a 2-parameter case as a heat map (paper Fig. 15).

    The first parameter is on x, the second on y; the black line is the
    mean's zero contour, dots are observations, the star the counterexample.
    """
    if len(case.parameters) != 2:
        raise FigureError(f"a robustness surface needs a 2-parameter case; {case.name!r} has "
                          f"{len(case.parameters)} parameters")
    x, y = (p.values for p in case.parameters)
    mean = state.mean.reshape(case.shape).T  # rows follow y, columns x
    figure = Figure(figsize=(8.0, 5.5))
    ax = figure.add_subplot()
    mesh = ax.pcolormesh(x, y, mean, shading="nearest", cmap="RdBu",
                         norm=TwoSlopeNorm(vmin=-1.0, vcenter=0.0, vmax=1.0))
    figure.colorbar(mesh, ax=ax, label="GP mean robustness [-]")
    if min(case.shape) >= 2 and mean.min() < 0.0 < mean.max():
        ax.contour(x, y, mean, levels=[0.0], colors="black", linewidths=1.2)
        ax.plot([], [], color="black", linewidth=1.2, label="mean = 0")
    observed = _points(state, case, "observations")
    ax.plot(observed[:, 0], observed[:, 1], "o", markerfacecolor="black",
            markeredgecolor="white", markersize=4, label=f"observations ({state.n_obs})")
    excluded = _points(state, case, "excluded")
    if excluded.size:
        ax.plot(excluded[:, 0], excluded[:, 1], "x", color="tab:orange", markersize=7,
                label=f"excluded (invalid runs, {len(excluded)})")
    if state.counterexample is not None:
        point = state.counterexample.point
        ax.plot([point[case.names[0]]], [point[case.names[1]]], "*", color="yellow",
                markeredgecolor="black", markersize=16, label="counterexample")
    ax.set_xlabel(_axis_label(case, 0))
    ax.set_ylabel(_axis_label(case, 1))
    lcb = "n/a" if np.isnan(state.min_lcb) else f"{state.min_lcb:+.3f}"
    ax.set_title(f"{verdict_title(state)}  (min LCB {lcb})", fontsize=11)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    figure.tight_layout()
    return figure


def worst_point(state: VerifierState, case: CaseDefinition) -> dict[str, float]:
    """The worst point found: the counterexample, else the lowest observation,
    else (no observation yet) the grid point of the lowest GP mean [units]."""
    found = state.counterexample or state.min_observed
    if found is not None:
        return {name: float(found.point[name]) for name in case.names}
    return case.point(int(np.argmin(state.mean)))


#: ``surfaces(i, j)``: the axes x, y of a slice over parameters i, j and the mean and
#: lower bound on it, each (len(y), len(x)) [-].
Surfaces = Callable[[int, int], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def robustness_slices(state: VerifierState, case: CaseDefinition, n_conf: float) -> Figure:
    """GP mean and LCB (mean − n_conf·std) [-] over every pair of a case's
    parameters, through :func:`worst_point` (the other parameters held at its
    values): one row per pair, mean left, LCB right, each with the mean's
    (resp. the LCB's) zero contour, the observations that lie on the slice
    and the worst point (star)."""
    k = len(case.parameters)
    if k < 3:
        raise FigureError(f"slices are for cases with more than two parameters; {case.name!r} "
                          f"has {k}")
    through = worst_point(state, case)
    at = [p.axis_index(through[p.name]) for p in case.parameters]
    mean = state.mean.reshape(case.shape)
    lcb = (state.mean - n_conf * state.std).reshape(case.shape)

    def surfaces(i: int, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        index = tuple(slice(None) if axis in (i, j) else at[axis] for axis in range(k))
        return (case.parameters[i].values, case.parameters[j].values, mean[index].T,
                lcb[index].T)

    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    return _slices(state, case, n_conf, through, pairs, surfaces)


def model_slices(state: VerifierState, case: CaseDefinition, n_conf: float,
                 through: Mapping[str, float], pairs: Sequence[tuple[int, int]],
                 predict: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], *,
                 resolution: int = 31) -> Figure:
    """The slices of :func:`robustness_slices` for a case without a grid: the mean
    and LCB of ``predict`` ((m, k) points [units] -> mean, std [-]) on a
    ``resolution``² grid over each of ``pairs`` of parameter axes, the others at
    ``through`` (the worst point)."""
    row = np.array([float(through[name]) for name in case.names])

    def surfaces(i: int, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        x = np.linspace(case.parameters[i].low, case.parameters[i].high, resolution)
        y = np.linspace(case.parameters[j].low, case.parameters[j].high, resolution)
        points = np.tile(row, (resolution * resolution, 1))
        grid_y, grid_x = np.meshgrid(y, x, indexing="ij")
        points[:, i], points[:, j] = grid_x.ravel(), grid_y.ravel()
        mean, std = predict(points)
        shape = (resolution, resolution)
        return x, y, mean.reshape(shape), (mean - n_conf * std).reshape(shape)

    return _slices(state, case, n_conf, through, list(pairs), surfaces)


def _slices(state: VerifierState, case: CaseDefinition, n_conf: float,
            through: Mapping[str, float], pairs: Sequence[tuple[int, int]],
            surfaces: Surfaces) -> Figure:
    k = len(case.parameters)
    observed = _points(state, case, "observations")
    figure = Figure(figsize=(10.0, 3.3 * len(pairs) + 0.8), layout="constrained")
    axes = figure.subplots(len(pairs), 2, squeeze=False)
    norm = TwoSlopeNorm(vmin=-1.0, vcenter=0.0, vmax=1.0)
    for row, (i, j) in enumerate(pairs):
        x, y, mean, lcb = surfaces(i, j)
        others = [axis for axis in range(k) if axis not in (i, j)]
        on_slice = np.all(np.isclose(observed[:, others], [through[case.names[a]] for a in others]),
                          axis=1) if observed.size else np.zeros(0, dtype=bool)
        for column, (surface, label) in enumerate(((mean, "GP mean"),
                                                   (lcb, f"LCB (mean − {n_conf:g}·std)"))):
            ax = axes[row, column]
            mesh = ax.pcolormesh(x, y, np.clip(surface, -1.0, 1.0), shading="nearest",
                                 cmap="RdBu", norm=norm)
            if min(surface.shape) >= 2 and surface.min() < 0.0 < surface.max():
                ax.contour(x, y, surface, levels=[0.0], colors="black", linewidths=1.0)
            if on_slice.any():
                ax.plot(observed[on_slice, i], observed[on_slice, j], "o",
                        markerfacecolor="black", markeredgecolor="white", markersize=4)
            ax.plot([through[case.names[i]]], [through[case.names[j]]], "*", color="yellow",
                    markeredgecolor="black", markersize=14)
            ax.set_xlabel(_axis_label(case, i))
            ax.set_ylabel(_axis_label(case, j))
            fixed = ", ".join(f"{case.names[a]} = {through[case.names[a]]:g}" for a in others)
            # Past four parameters the values held are listed once, in the title.
            ax.set_title(f"{label}; {fixed}" if k <= 4 else label, fontsize=9)
    figure.colorbar(mesh, ax=axes, label="ρ [-] (clipped to ±1)", shrink=0.6)
    lcb_text = "n/a" if np.isnan(state.min_lcb) else f"{state.min_lcb:+.3f}"
    held = "" if k <= 4 else "\nthe others at " + textwrap.fill(
        ", ".join(f"{name} = {through[name]:.4g}" for name in case.names), 110)
    figure.suptitle(f"{verdict_title(state)}  (min LCB {lcb_text})\nslices through the worst "
                    f"point found (star); dots: the observations on each slice{held}",
                    fontsize=11)
    return figure


def marker_spacing(duration: float) -> float:
    """Seconds between time-lapse markers for a run of ``duration`` [s]."""
    for spacing in _MARKER_SPACINGS:
        if duration / spacing <= _MAX_MARKERS:
            return spacing
    return _MARKER_SPACINGS[-1]


def _draw_perception(axes: Any, perceived: Sequence[PerceivedInput]) -> None:
    """Overlay what the CA system perceived: the measured own ship (small blue dots)
    and each track's positions (one colour per track id, crosses), so that a late
    track start, a jump or a clutter track away from every vessel shows against
    the truth; each track is labelled at its first position with its id and the
    time it was first perceived [s]."""
    axes.plot([p.ownship.east for p in perceived], [p.ownship.north for p in perceived], ".",
              color="tab:blue", markersize=1.5, alpha=0.6, label="own ship, measured")
    tracks: dict[int, list[tuple[float, float, float]]] = {}
    for p in perceived:
        for track in p.tracks:
            tracks.setdefault(track.id, []).append((p.t, track.north, track.east))
    for number, (track_id, fixes) in enumerate(sorted(tracks.items())):
        t, north, east = np.array(fixes).T
        axes.plot(east, north, "x", color=_TRACK_COLOURS[number % len(_TRACK_COLOURS)],
                  markersize=2.5, linewidth=0.6, alpha=0.8,
                  label="tracks (perceived)" if number == 0 else None)
        axes.annotate(f"track {track_id} ({t[0]:g} s)", (east[0], north[0]),
                      textcoords="offset points", xytext=(4, -9), fontsize=6,
                      color=_TRACK_COLOURS[number % len(_TRACK_COLOURS)])


def time_lapse(data: TimeLapse, *, title: str, falsified: tuple[str, ...] = ()) -> Figure:
    """Tracks and online robustness of one run (paper Fig. 18).

    Left: own ship (blue) and obstacles in NED, east [m] on x and north [m]
    on y, equal aspect, the planned route dashed; markers at every
    :func:`marker_spacing` seconds are labelled with the time and joined by
    a thin line between own ship and each obstacle. Right: the online
    robustness of each requirement against time [s], its interval ("possible
    final values") shaded until it closes on the final value at the run's
    end, titled in red where the run violates it; ``falsified`` names the
    requirements whose counterexample this run is. A run with perception
    (``data.perceived``) also shows what the CA system perceived: the
    measured own ship and the tracks at each decision (:func:`_draw_perception`).
    Land and shallow water (``data.static_obstacles``) are filled under the tracks.
    """
    n_requirements = len(data.requirements)
    figure = Figure(figsize=(13.0, max(5.0, 2.0 * n_requirements + 1.0)))
    grid = figure.add_gridspec(n_requirements, 2, width_ratios=(1.25, 1.0))
    tracks = figure.add_subplot(grid[:, 0])
    tracks.plot(data.route_east, data.route_north, "--", color="0.6", linewidth=1.0,
                label="planned route")
    spacing = marker_spacing(float(data.t[-1] - data.t[0])) if data.samples > 1 else 1.0
    marks = np.flatnonzero(np.isclose(np.mod(data.t, spacing), 0.0)
                           | np.isclose(np.mod(data.t, spacing), spacing))
    marks = np.union1d(marks, [data.samples - 1])
    vessels = [("own ship", data.ownship, "tab:blue")] + [
        (name, data.obstacles[:, k], f"C{k + 1}") for k, name in enumerate(data.obstacle_ids)]
    for label, states, colour in vessels:
        tracks.plot(states[:, 1], states[:, 0], color=colour, linewidth=1.8, label=label)
        tracks.plot(states[marks, 1], states[marks, 0], "o", color=colour, markersize=4)
        tracks.plot(states[0, 1], states[0, 0], "s", color=colour, markersize=6)
        tracks.annotate(label, (states[0, 1], states[0, 0]), textcoords="offset points",
                        xytext=(6, 6), fontsize=8, fontweight="bold", color=colour)
    for k in range(len(data.obstacle_ids)):
        for i in marks:
            tracks.plot([data.ownship[i, 1], data.obstacles[i, k, 1]],
                        [data.ownship[i, 0], data.obstacles[i, k, 0]],
                        color="0.7", linewidth=0.5, linestyle=":")
    # Frame the vessels, not the whole route (it runs far beyond the encounter),
    # and no narrower than half the longer side, so a straight track is no sliver.
    positions = np.concatenate([data.ownship[:, :2], data.obstacles[:, :, :2].reshape(-1, 2)])
    low, high = positions.min(axis=0), positions.max(axis=0)
    centre = 0.5 * (low + high)
    half = np.maximum(0.5 * (high - low), 0.25 * float(np.max(high - low)))
    half = np.maximum(1.08 * half, 50.0)
    tracks.set_xlim(centre[1] - half[1], centre[1] + half[1])
    tracks.set_ylim(centre[0] - half[0], centre[0] + half[0])
    crowded = 0.03 * float(np.max(2.0 * half))  # [m]: closer labels would overlap
    for v, (_, states, colour) in enumerate(vessels):
        last = None
        for i in marks:
            if last is not None and np.hypot(*(states[i, :2] - states[last, :2])) < crowded:
                continue  # e.g. a stationary obstacle: label its position once
            last = i
            # Own ship's labels to the right, the obstacles' to the left: they meet.
            tracks.annotate(f"{data.t[i]:g} s", (states[i, 1], states[i, 0]),
                            textcoords="offset points", xytext=(5, 3) if v == 0 else (-5, -3),
                            ha="left" if v == 0 else "right", va="bottom" if v == 0 else "top",
                            fontsize=7, color=colour)
    if data.perceived:
        _draw_perception(tracks, data.perceived)
    draw_static_obstacles(tracks, data.static_obstacles, data.draught)
    tracks.set_aspect("equal", adjustable="box")
    tracks.set_xlabel("east [m]")
    tracks.set_ylabel("north [m]")
    tracks.set_title(f"tracks (markers every {spacing:g} s, squares at t = {data.t[0]:g} s)",
                     fontsize=10)
    tracks.grid(True, alpha=0.3)
    tracks.legend(loc="best", fontsize=8)
    first = None
    for r, name in enumerate(data.requirements):
        ax = figure.add_subplot(grid[r, 1], sharex=first)
        first = first or ax
        # At the last sample the run has ended: the interval is the final value.
        ax.fill_between(data.t, data.lower[:, r], data.upper[:, r], color="tab:green",
                        alpha=0.15, linewidth=0, label="possible final values")
        ax.plot(data.t, data.robustness[:, r], color="tab:green", linewidth=1.5,
                label="robustness so far")
        ax.axhline(0.0, color="black", linewidth=0.8, linestyle="--")
        ax.set_ylim(-1.1, 1.1)
        ax.set_ylabel("ρ [-]")
        final = data.final[name]
        ax.set_title(f"{name}: final ρ = {final:+.4f}"
                     + ("  (the case's counterexample)" if name in falsified else ""),
                     fontsize=10, color=_FALSIFIED_COLOUR if final < 0 else "black")
        ax.grid(True, alpha=0.3)
        if r == 0:
            ax.legend(loc="lower left", fontsize=7)
        if r == n_requirements - 1:
            ax.set_xlabel("time [s]")
    figure.suptitle(title, fontsize=12)
    figure.tight_layout()
    return figure


def validation(errors: NormalizedErrors, *, title: str) -> Figure:
    """Normalised errors of a GP (paper eq. 24): histogram with the fitted and the
    theoretical N(0, 1) density, and the normal probability plot (Figs. 19, 20)."""
    figure = Figure(figsize=(11.0, 4.5))
    hist, prob = figure.subplots(1, 2)
    edges = errors.histogram_edges
    hist.stairs(errors.histogram_density, edges, fill=True, color="tab:blue", alpha=0.35,
                label=f"normalised errors (n = {errors.errors.size})")
    span = max(4.0, float(np.max(np.abs(edges))))
    z = np.linspace(-span, span, 400)
    hist.plot(z, stats.norm.pdf(z), color="black", linewidth=1.4, label="N(0, 1)")
    hist.plot(z, stats.norm.pdf(z, errors.mean, errors.std), color="tab:red", linewidth=1.2,
              linestyle="--", label=f"fit N({errors.mean:.3f}, {errors.std:.3f}²)")
    hist.set_xlabel("normalised error e_n = (ρ − mean) / std [-]")
    hist.set_ylabel("density [-]")
    hist.set_title("distribution of normalised errors", fontsize=10)
    hist.legend(fontsize=8)
    hist.grid(True, alpha=0.3)
    slope, intercept, r = errors.probplot_fit
    prob.plot(errors.probplot_quantiles, errors.probplot_ordered, "o", color="tab:blue",
              markersize=3, label="ordered errors")
    q = np.array([errors.probplot_quantiles[0], errors.probplot_quantiles[-1]])
    prob.plot(q, slope * q + intercept, color="tab:red", linewidth=1.2,
              label=f"least squares: slope {slope:.3f}, r = {r:.3f}")
    prob.plot(q, q, color="black", linewidth=0.8, linestyle=":", label="N(0, 1)")
    prob.set_xlabel("theoretical N(0, 1) quantile [-]")
    prob.set_ylabel("ordered normalised error [-]")
    prob.set_title("normal probability plot", fontsize=10)
    prob.legend(fontsize=8)
    prob.grid(True, alpha=0.3)
    figure.suptitle(title, fontsize=12)
    figure.tight_layout()
    return figure


__all__ = ["DPI", "FigureError", "marker_spacing", "png_bytes", "robustness_curve",
           "robustness_slices", "robustness_surface", "time_lapse", "validation",
           "verdict_title", "worst_point"]


#: The smallest violation probability the violation map shows (log scale).
_VIOLATION_FLOOR = 1e-12


def violation_map(state: VerifierState, case: CaseDefinition) -> Figure:
    """A stochastic case's violation probability (``state.violation``, flat grid order):
    its estimate Φ(−mean/√ĝ) and upper bound Φ(−(mean − c·std)/√g_U) over the
    parameters on a log scale with the claim's p, the runs spent at each grid
    point, and the counterexample's point (1 parameter: curves and bars; 2:
    heat maps of the bound and the runs)."""
    violation = state.violation
    if violation is None:
        raise FigureError(f"{case.name!r}/{state.requirement} is not a stochastic case's state")
    if len(case.parameters) not in (1, 2):
        raise FigureError(f"a violation map needs 1 or 2 parameters; {case.name!r} has "
                          f"{len(case.parameters)}")
    estimate = np.clip(violation.estimate, _VIOLATION_FLOOR, 1.0)
    upper = np.clip(violation.upper, _VIOLATION_FLOOR, 1.0)
    p = violation.violation_probability
    title = f"{verdict_title(state)}: violation probability (p = {p:g})"
    if len(case.parameters) == 1:
        x = case.grid[:, 0]
        figure = Figure(figsize=(8.0, 6.0))
        top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
        top.semilogy(x, upper, color="tab:red", linewidth=1.4, label="upper bound")
        top.semilogy(x, estimate, color="tab:blue", linewidth=1.4, label="estimate")
        top.axhline(p, color="black", linewidth=0.9, linestyle="--", label=f"p = {p:g}")
        if violation.counterexample is not None:
            top.plot([x[violation.counterexample.index]], [upper[violation.counterexample.index]],
                     "*", color=_FALSIFIED_COLOUR, markersize=14, label="counterexample")
        top.set_ylim(_VIOLATION_FLOOR, 1.5)
        top.set_ylabel("P(run violates)")
        top.set_title(title, fontsize=11)
        top.grid(True, alpha=0.3, which="both")
        top.legend(loc="lower left", fontsize=8, framealpha=0.9)
        step = case.parameters[0].step
        bottom.bar(x, violation.runs, width=0.8 * step, color="0.35")
        bottom.set_ylabel("runs")
        bottom.set_xlabel(_axis_label(case, 0))
        bottom.grid(True, alpha=0.3)
        figure.tight_layout()
        return figure
    x, y = (parameter.values for parameter in case.parameters)
    figure = Figure(figsize=(12.0, 5.0))
    left, right = figure.subplots(1, 2)
    mesh = left.pcolormesh(x, y, upper.reshape(case.shape).T, shading="nearest", cmap="magma_r",
                           norm=LogNorm(vmin=_VIOLATION_FLOOR, vmax=1.0))
    figure.colorbar(mesh, ax=left, label="upper bound of P(run violates)")
    if upper.min() < p < upper.max():
        left.contour(x, y, upper.reshape(case.shape).T, levels=[p], colors="black",
                     linewidths=0.9)
    if violation.counterexample is not None:
        point = case.grid[violation.counterexample.index]
        left.plot([point[0]], [point[1]], "*", color=_FALSIFIED_COLOUR, markersize=14)
    left.set_title(f"upper bound (contour: p = {p:g})", fontsize=10)
    runs = right.pcolormesh(x, y, violation.runs.reshape(case.shape).T, shading="nearest",
                            cmap="Greys")
    figure.colorbar(runs, ax=right, label="runs")
    right.set_title("runs per grid point", fontsize=10)
    for ax in (left, right):
        ax.set_xlabel(_axis_label(case, 0))
        ax.set_ylabel(_axis_label(case, 1))
    figure.suptitle(title, fontsize=11)
    figure.tight_layout()
    return figure
