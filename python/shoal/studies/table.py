"""One run's metrics as a row of a results table: the columns sweeps and comparisons share, with units."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pyarrow as pa


#: (column, kind, unit) of the metrics in a results table; see :func:`shoal.running.metrics.summarize`.
METRIC_COLUMNS: list[tuple[str, str, str | None]] = [
    ("n_agents", "int", None),
    ("duration_s", "float", "s"),
    ("steps", "int", None),
    ("outcome", "str", None),
    ("stalled_auvs", "int", None),
    ("all_arrived", "bool", None),
    ("arrived", "int", None),
    ("all_in_at_end", "bool", None),
    ("in_at_end", "int", None),
    ("last_arrival_s", "float", "s"),
    ("mean_arrival_s", "float", "s"),
    ("min_clearance_m", "float", "m"),
    ("min_clearance_auv", "int", None),
    ("min_clearance_obstacle", "int", None),
    ("min_clearance_time_s", "float", "s"),
    ("min_separation_m", "float", "m"),
    ("min_separation_time_s", "float", "s"),
    ("collisions", "int", None),
    ("collisions_between_auvs", "int", None),
    ("collisions_with_obstacles", "int", None),
    ("mean_order", "float", None),
    ("max_close_pair_fraction", "float", None),
    ("min_connectivity", "float", None),
    ("max_components", "int", None),
    ("final_components", "int", None),
    ("final_deviation_energy_m2", "float", "m²"),
    ("mean_path_length_m", "float", "m"),
    ("total_control_effort_m2_s3", "float", "m²/s³"),
    ("reachable", "bool", None),
    ("planned_path_length_m", "float", "m"),
    ("navigation_error_mean_m", "float", "m"),
    ("navigation_error_max_m", "float", "m"),
    ("slot_error_rms_m", "float", "m"),
    ("slot_error_max_m", "float", "m"),
    ("time_in_formation_fraction", "float", None),
    ("coverage_fraction", "float", None),
    ("overlap_fraction", "float", None),
    ("arrival_time_s", "float_list", "s"),
    ("metrics_json", "str", None),
]


def arrow_type(kind: str) -> pa.DataType:
    """The Arrow type of a metric column of ``kind``."""
    if kind == "float_list":
        return pa.list_(pa.field("element", pa.float64()))  # named as Parquet names list items
    return {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "str": pa.string()}[kind]


def metric_cells(metrics: dict[str, Any]) -> dict[str, Any]:
    """The metrics of one run as results-table cells."""
    arrivals = [a for a in metrics["arrival_time_s"] if a is not None]
    cells = {name: metrics.get(name) for name, _, _ in METRIC_COLUMNS}
    cells["stalled_auvs"] = len(metrics["stalled"]) if "stalled" in metrics else None
    cells["mean_arrival_s"] = float(np.mean(arrivals)) if arrivals else None
    cells["mean_path_length_m"] = float(np.mean(metrics["path_length_m"])) if metrics["path_length_m"] else None
    cells["total_control_effort_m2_s3"] = float(np.sum(metrics["control_effort_m2_s3"]))
    cells["arrival_time_s"] = list(metrics["arrival_time_s"])
    cells["planned_path_length_m"] = metrics["guidance"]["path_length_m"] if "guidance" in metrics else None
    cells["metrics_json"] = json.dumps(metrics, sort_keys=True, allow_nan=False)
    return cells
