"""The Python entry point for notebooks and scripts: :func:`run_scenario` runs a scenario as ``foma run`` does.

>>> from scenarios.apps.api import run_scenario
>>> result = run_scenario("hil_broadside_demo", overrides={"duration_s": 4})
>>> result.metrics                       # one row per variant, the metrics of summary.json (SI)
>>> result.traces["foma_ff"]             # a pandas DataFrame per variant, indexed by time_s
>>> fig = result.plot("yaw_rate")        # a matplotlib Figure (the report's figures: FIGURE_NAMES)
>>> lin = result.linearize()             # the linear vehicle about straight running at the scenario speed
>>> plant = result.as_nlsys("foma_ff")   # the coupled vehicle + steering plant for python-control

The scenario is validated and resolved as by the command line (the same error, a
:class:`~scenarios.core.parameters.ParameterError` naming the field), every variant runs through
:func:`scenarios.apps.run.run_resolved`, and the result carries the checks and the summary that
``foma run`` writes to ``summary.json`` (:meth:`ScenarioResult.write` writes the same folder). Variants
and metrics are read from the run, so a variant or metric added to the scenario or to the summary
appears here without a change.
"""

from __future__ import annotations

import copy
import functools
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scenarios.apps.run import RunResult, complete_checks, format_table, run_resolved, summary_dict
from scenarios.core.parameters import ParameterError
from scenarios.runtime.resolve import Resolved, naming_file

if TYPE_CHECKING:
    import control
    import pandas as pd
    from matplotlib.figure import Figure

#: the source name of a scenario given as a dict (in error messages; relative preset and table files are
#: looked up in ``base_dir``)
DICT_SOURCE = "scenario dict"
#: the figures :meth:`ScenarioResult.plot` draws (those of ``foma report``)
#: the report's figures (:func:`scenarios.outputs.report_figures.build_figures`; motor_voltage only with a motor)
FIGURE_NAMES = ("deviations", "heading", "paths", "yaw_rate", "wheel_angle", "motor_voltage")


def _scenario_data(scenario: str | Path | Mapping[str, Any]) -> tuple[dict[str, Any], Path | None]:
    """(the scenario as written, its file; None for a dict)."""
    from scenarios.core.parameters import read_yaml_mapping
    from scenarios.runtime.schema import scenario_path

    if isinstance(scenario, Mapping):
        return copy.deepcopy(dict(scenario)), None
    if isinstance(scenario, (str, Path)):
        path = scenario_path(str(scenario))
        return read_yaml_mapping(path), path
    raise TypeError(f"scenario: expected a file path, a bundled scenario's name or a dict, "
                    f"got {type(scenario).__name__}")


def load(scenario: str | Path | Mapping[str, Any], overrides: Mapping[str, Any] | None = None,
         base_dir: str | Path | None = None) -> Resolved:
    """Validate and resolve ``scenario`` (a file path, a bundled name as in ``foma list``, or a dict as a
    scenario file holds it) with ``overrides`` (dotted path -> value, as a sweep's ``overrides``: ``duration_s``,
    ``turret.azimuth_deg``, ``firing.events.0.time_s``, ``variants`` ...).

    ``base_dir``: where a dict's relative preset and table files are (default: the working directory).
    Raises :class:`~scenarios.core.parameters.ParameterError` naming the file (or ``scenario dict``) and the field.
    """
    from scenarios.apps.sweep import set_path
    from scenarios.runtime.resolve import resolve
    from scenarios.runtime.schema import parse_scenario

    data, path = _scenario_data(scenario)
    if path is None:
        path = Path(DICT_SOURCE) if base_dir is None else Path(base_dir) / DICT_SOURCE
    for key, value in (overrides or {}).items():
        set_path(data, str(key), copy.deepcopy(value), f"{path}: overrides")
    sc = parse_scenario(data, str(path))
    return resolve(sc, path)  # which also checks the run's memory


def run_scenario(scenario: str | Path | Mapping[str, Any], overrides: Mapping[str, Any] | None = None, *,
                 base_dir: str | Path | None = None) -> ScenarioResult:
    """Run every variant of ``scenario`` (:func:`load`'s arguments) as ``foma run`` does, without writing files.

    The run's warnings (shimmy, actuator capability: what ``foma run`` prints) are issued as
    :class:`RuntimeWarning` and kept in :attr:`ScenarioResult.warnings`.
    """
    res = load(scenario, overrides, base_dir)
    run = run_resolved(res)
    lines = complete_checks(run)
    for line in lines:
        warnings.warn(f"{res.scenario.name}: {line}", RuntimeWarning, stacklevel=2)
    return ScenarioResult(run, lines)


@dataclass(eq=False)
class ScenarioResult:
    """One run of every variant of a scenario (:func:`run_scenario`).

    ``run``: the command line's result (resolved scenario, per variant its metrics, design and traces array,
    the checks); ``warnings``: what ``foma run`` would have printed. Names and units as in a run folder:
    traces have the columns of :data:`scenarios.runtime.columns.ALL_COLUMNS`, metrics the keys of
    ``summary.json``, all SI.
    """

    run: RunResult
    warnings: list[str] = field(default_factory=list)

    @property
    def resolved(self) -> Resolved:
        return self.run.resolved

    @property
    def name(self) -> str:
        return self.resolved.scenario.name

    @property
    def variants(self) -> list[str]:
        """The variants in run order."""
        return [v.name for v in self.run.variants]

    @functools.cached_property
    def summary(self) -> dict[str, Any]:
        """What ``foma run`` writes to ``summary.json`` (scenario resolved, per variant metrics and design, checks,
        acceptance)."""
        return summary_dict(self.run)

    @functools.cached_property
    def traces(self) -> dict[str, pd.DataFrame]:
        """Per variant a DataFrame of its traces, indexed by ``time_s`` [s], one column per trace (SI)."""
        import pandas as pd

        from scenarios.runtime.columns import ALL_COLUMNS

        return {v.name: pd.DataFrame(v.traces, columns=list(ALL_COLUMNS)).set_index("time_s")
                for v in self.run.variants}

    @functools.cached_property
    def metrics(self) -> pd.DataFrame:
        """One row per variant (index ``variant``), one column per metric of ``summary.json`` (SI; a metric that
        is None there, e.g. a settling time of a run that has not settled, is NaN; a metric that is not a number
        keeps its values)."""
        import pandas as pd

        rows = {name: entry["metrics"] for name, entry in self.summary["variants"].items()}
        frame = pd.DataFrame.from_dict(rows, orient="index")
        for column in frame.columns:
            try:
                frame[column] = pd.to_numeric(frame[column]).astype(float)
            except (TypeError, ValueError):
                continue  # not a number: left as the summary has it
        frame.index.name = "variant"
        return frame

    def table(self) -> str:
        """The comparison table that ``foma run`` prints (human units)."""
        return format_table(self.run)

    def figures(self) -> dict[str, Figure]:
        """Every figure of ``foma report`` by name (:data:`FIGURE_NAMES`), each a matplotlib Figure."""
        from scenarios.outputs.report import build_figures
        from scenarios.outputs.runfolder import make_run
        from scenarios.runtime.columns import ALL_COLUMNS

        traces = {v.name: dict(zip(ALL_COLUMNS, v.traces.T, strict=True)) for v in self.run.variants}
        return build_figures(make_run(self.summary, traces))

    def plot(self, name: str = "yaw_rate") -> Figure:
        """One figure of :data:`FIGURE_NAMES` (the report's: deviations, absolute heading, paths with the road,
        yaw rate and wheel angle per variant, motor voltage), the shots marked. ValueError naming the choices
        for another name."""
        if name not in FIGURE_NAMES:
            raise ValueError(f"plot: name must be one of {', '.join(FIGURE_NAMES)}, got {name!r}")
        return self.figures()[name]

    def _closed_loop(self, variant: str | None):
        from scenarios.runtime.compose import build_closed_loop

        chosen = self.variants[0] if variant is None else variant
        by_name = {v.name: v for v in self.resolved.variants}
        if chosen not in by_name:
            raise ValueError(f"variant: must be one of {', '.join(by_name)}, got {chosen!r}")
        with naming_file(self.resolved.source_path):
            return build_closed_loop(self.resolved, by_name[chosen])

    def as_nlsys(self, variant: str | None = None) -> control.NonlinearIOSystem:
        """The coupled plant (vehicle + steering plant) of ``variant`` (default: the first) as a python-control
        ``NonlinearIOSystem`` (:func:`scenarios.runtime.nlsys.as_nlsys`: inputs, states and outputs named).
        Its state at time zero: :meth:`initial_state`."""
        from scenarios.runtime.nlsys import as_nlsys

        return as_nlsys(self._closed_loop(variant), name=f"{self.name}_{variant or self.variants[0]}")

    def initial_state(self, variant: str | None = None):
        """The state at time zero of ``variant``'s :meth:`as_nlsys` system, in its state order."""
        from scenarios.runtime.nlsys import initial_state

        return initial_state(self._closed_loop(variant))

    def linearize(self, tyre_relaxation: bool | None = None, roll: bool | None = None,
                  path: bool = False) -> control.StateSpace:
        """The scenario's vehicle linearised about straight running at the scenario speed
        (:func:`vehicle.linearize`: a named ``StateSpace``, input ``road_wheel_angle_rad`` and the disturbances).

        ``tyre_relaxation``, ``roll``: default the vehicle's own (as the controllers' design model);
        ``path``: add heading and lateral offset.
        """
        import vehicle

        veh = self.resolved.vehicle
        return vehicle.linearize(veh, self.resolved.speed_m_s,
                                 veh.tyre.relaxation_enabled if tyre_relaxation is None else tyre_relaxation,
                                 roll=veh.roll.enabled if roll is None else roll, path=path)

    def write(self, out: str | Path) -> Path:
        """Write ``summary.json`` and ``traces/<variant>.csv`` to ``out`` as ``foma run --no-rrd`` does (replaces
        only a folder foma wrote, or an empty one); returns the folder."""
        from scenarios.outputs.files import check_output_location, write_outputs

        target = check_output_location(Path(out))
        return write_outputs(target, self.summary, {v.name: v.traces for v in self.run.variants})


__all__ = ["DICT_SOURCE", "FIGURE_NAMES", "ParameterError", "ScenarioResult", "load", "run_scenario"]
