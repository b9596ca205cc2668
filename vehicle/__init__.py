"""Multi-axle yaw-plane vehicle model.

Public API: :func:`list_presets`, :func:`load_preset`, :func:`linearize`, the parameter models
(:class:`VehicleParams`, :class:`AxleParams`), :func:`steady_cornering`, :func:`with_options`, and the
compiled dynamics in :mod:`vehicle.model` (``derivatives``/``outputs``/``evaluate`` with named state,
input and output indices). Parameters enter the compiled code as ``params.numeric()``.
"""

from vehicle.linear import SteadyCornering, linearize, steady_cornering
from vehicle.params import (
    AxleParams,
    MagicFormulaCoefficients,
    RollParams,
    TyreParams,
    VehicleNumeric,
    VehicleParams,
    consistent_overrides,
    list_presets,
    load_preset,
    load_preset_with_sources,
    static_axle_loads,
    to_numeric,
    with_options,
)

__all__ = [
    "AxleParams",
    "MagicFormulaCoefficients",
    "RollParams",
    "SteadyCornering",
    "TyreParams",
    "VehicleNumeric",
    "VehicleParams",
    "consistent_overrides",
    "linearize",
    "list_presets",
    "load_preset",
    "load_preset_with_sources",
    "static_axle_loads",
    "steady_cornering",
    "to_numeric",
    "with_options",
]
