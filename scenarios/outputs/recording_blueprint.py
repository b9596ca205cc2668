"""The stored viewer layout of ``run.rrd``, sized for a 1600 x 1000 screen.

Tabs: yaw & heading; road-wheel (one command-against-actual view per variant); steering motor;
disturbance & loads; top-down (the along-road frame with every hull, the road and a scale, over the
distance from the road); scenario & metrics (Markdown and the shot log). Views are at least 780 px
wide (two columns), so the time axis keeps its 1 s ticks. egui draws a legend inside its plot, so
one view per tab shows the variants' legend, in its top right corner, over a band that its y range
keeps free of data (:func:`legend_range`); the tab's other views use the same colours and hide
theirs (the top-down tab's key is in its 2-D view). The road-wheel views name their four colours in
the title instead. Hovering a plot lists
every series at that time.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import rerun.blueprint as rrb

from scenarios.outputs.recording_layout import (
    ABOUT_PATH,
    EVENTS_PATH,
    TOPDOWN_PATH,
    WHEEL_SERIES,
    Series,
    series_by_key,
    variant_root,
)

#: legend row and frame heights in screen pixels (egui's default style, read off the viewer's screenshots)
LEGEND_ROW_PX = 20.0
LEGEND_FRAME_PX = 24.0
#: plot height [px] of a view in a two-row tab on a 1600 x 1000 screen (time panel expanded)
TWO_ROW_PLOT_PX = 290.0

#: (tab, series keys) of the tabs of overlaid series, two columns, the legend in the first view
TAB_SERIES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("yaw & heading", ("yaw_rate_deg_s", "heading_dev_deg", "heading_deg", "lateral_dev_m")),
    ("steering motor", ("motor_voltage_v", "motor_current_a")),
    ("disturbance & loads", ("recoil_force_kn", "dist_yaw_moment_knm", "sideslip_deg", "lateral_accel_m_s2")),
)


@dataclass(frozen=True)
class TopDownLayout:
    """What the top-down view shows: its bounds in view coordinates [m] and the lateral exaggeration."""

    x_range: tuple[float, float]
    y_range: tuple[float, float]
    exaggeration: float


def legend_range(lo: float, hi: float, rows: int, plot_px: float) -> tuple[float, float]:
    """Y range holding ``[lo, hi]`` (5 % margins) under a free band as tall as a legend of ``rows`` entries."""
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    lo, hi = lo - 0.05 * span, hi + 0.05 * span
    share = min(0.6, (rows * LEGEND_ROW_PX + LEGEND_FRAME_PX) / plot_px)
    return lo, hi + (hi - lo) * share / (1.0 - share)


def _series_view(series: Series, variants: Sequence[str], legend: bool, plot_px: float,
                 ranges: Mapping[str, tuple[float, float]]) -> rrb.TimeSeriesView:  # fmt: skip
    """Every variant's ``series``; with ``legend`` the legend over a band kept free of data."""
    kwargs = {}
    if legend and series.key in ranges:
        kwargs["axis_y"] = rrb.ScalarAxis(range=legend_range(*ranges[series.key], len(variants), plot_px))
    return rrb.TimeSeriesView(
        name=f"{series.title} [{series.unit}]",
        origin="/",
        contents=[f"+ {variant_root(v)}/{series.key}" for v in variants],
        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop, visible=legend),
        interaction=rrb.PlotInteraction(tooltip_mode="All"),
        axis_x=rrb.TimeAxis(link="LinkToGlobal"),
        **kwargs,
    )


def _series_tab(tab: str, keys: Sequence[str], variants: Sequence[str],
                ranges: Mapping[str, tuple[float, float]]) -> rrb.Container:  # fmt: skip
    by_key = series_by_key()
    views = [_series_view(by_key[k], variants, i == 0, TWO_ROW_PLOT_PX, ranges) for i, k in enumerate(keys)]
    if len(views) <= 2:
        return rrb.Vertical(*views, name=tab)
    return rrb.Grid(*views, grid_columns=2, name=tab)


def wheel_view_name(variant: str) -> str:
    colours = ", ".join(f"{s.label} {colour}" for s, _rgb, colour, _w in WHEEL_SERIES)
    return f"{variant}: road-wheel angle [deg], {colours}"


def _wheel_tab(variants: Sequence[str]) -> rrb.Grid:
    """One view per variant: actual, command, driver and FOMA correction [deg], colours named in the title."""
    views = [
        rrb.TimeSeriesView(
            name=wheel_view_name(v),
            origin="/",
            contents=[f"+ {variant_root(v)}/{s.key}" for s, *_ in WHEEL_SERIES],
            plot_legend=rrb.PlotLegend(visible=False),
            interaction=rrb.PlotInteraction(tooltip_mode="All"),
            axis_x=rrb.TimeAxis(link="LinkToGlobal"),
        )
        for v in variants
    ]
    return rrb.Grid(*views, grid_columns=min(2, len(views)), name="road-wheel: command against actual")


def _topdown_tab(variants: Sequence[str], topdown: TopDownLayout | None,
                 ranges: Mapping[str, tuple[float, float]]) -> rrb.Vertical:  # fmt: skip
    kwargs = {}
    name = "Top-down along the road [m]: x distance driven, y distance from the road"
    if topdown is not None:
        kwargs["visual_bounds"] = rrb.VisualBounds2D(x_range=topdown.x_range, y_range=topdown.y_range)
        name += f" x{topdown.exaggeration:g} (hulls true size)"
    plan = rrb.Spatial2DView(
        name=name,
        origin="/",
        contents=[f"+ {TOPDOWN_PATH}/**"] + [f"+ {variant_root(v)}/topdown/**" for v in variants],
        background=[18, 22, 28],
        **kwargs,
    )
    offset = _series_view(series_by_key()["road_offset_m"], variants, False, TWO_ROW_PLOT_PX, ranges)
    return rrb.Vertical(plan, offset, row_shares=[3, 2], name="top-down")


def _text_tab() -> rrb.Horizontal:
    return rrb.Horizontal(
        rrb.TextDocumentView(name="Scenario and metrics", origin=ABOUT_PATH),
        rrb.TextLogView(name="Shots", origin=EVENTS_PATH),
        column_shares=[2, 1],
        name="scenario & metrics",
    )


def make_blueprint(variants: Sequence[str], topdown: TopDownLayout | None = None,
                   ranges: Mapping[str, tuple[float, float]] | None = None) -> rrb.Blueprint:  # fmt: skip
    """The tabs for ``variants`` (in run order). ``ranges``: data range per series key of the views that
    show a legend (:func:`legend_range`); without one a view keeps the viewer's automatic range."""
    ranges = ranges or {}
    (yaw, yaw_keys), (motor, motor_keys), (loads, load_keys) = TAB_SERIES
    tabs = rrb.Tabs(
        _series_tab(yaw, yaw_keys, variants, ranges),
        _wheel_tab(variants),
        _series_tab(motor, motor_keys, variants, ranges),
        _series_tab(loads, load_keys, variants, ranges),
        _topdown_tab(variants, topdown, ranges),
        _text_tab(),
        active_tab=0,
    )
    return rrb.Blueprint(
        tabs,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="expanded"),
    )
