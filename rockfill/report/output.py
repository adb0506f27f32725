"""Writing results: atomic CSV/JSON files, figures as PNG and SVG, readable tables on the terminal.

Every file goes through :func:`rockfill.atomic.atomic_write`, so a run killed mid-write never
leaves a half-written result.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.atomic import atomic_write, atomic_write_text


def to_jsonable(obj):
    """Turn dataclasses, numpy scalars/arrays, DataFrames and NaN into plain JSON values."""
    # plain values first: an oedometer checkpoint converts ~35k of them after every level
    t = type(obj)
    if t is float:
        return obj if math.isfinite(obj) else None
    if t is int or t is str or t is bool or obj is None:
        return obj
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not f.name.startswith("_")}
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, pd.DataFrame):
        return [to_jsonable(r) for r in obj.to_dict(orient="records")]
    if isinstance(obj, pd.Series):
        return to_jsonable(obj.to_dict())
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return None if math.isnan(v) or math.isinf(v) else v
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path, obj) -> Path:
    """Write ``obj`` (dataclasses, arrays, frames allowed) as indented JSON, atomically."""
    return atomic_write_text(path, json.dumps(to_jsonable(obj), indent=2) + "\n")


def write_csv(path, df: pd.DataFrame, float_format: str = "%.6g") -> Path:
    """Write a DataFrame as CSV, atomically (floats to 6 significant digits unless ``float_format``)."""
    return atomic_write_text(path, df.to_csv(index=False, float_format=float_format))


#: the formats a figure may be saved in (``ROCKFILL_FIGURE_FORMATS``)
FIGURE_FORMATS = ("png", "svg", "pdf", "eps")


def figure_formats() -> tuple[str, ...]:
    """The formats every figure is saved in: ``png, svg`` unless ``ROCKFILL_FIGURE_FORMATS`` says
    otherwise (comma-separated, e.g. ``png,svg,pdf`` for a paper's PDF figures).

    SVG stays among them: the HTML pages link the SVGs.
    """
    import os

    from rockfill.errors import InputError

    raw = os.environ.get("ROCKFILL_FIGURE_FORMATS", "png,svg")
    formats = tuple(dict.fromkeys(f.strip().lower() for f in raw.split(",") if f.strip()))
    bad = [f for f in formats if f not in FIGURE_FORMATS]
    if bad or "svg" not in formats:
        raise InputError("unknown figure format" if bad else "no svg, which the HTML pages link",
                         source="environment", field="ROCKFILL_FIGURE_FORMATS", value=raw,
                         allowed=f"a comma-separated choice of {', '.join(FIGURE_FORMATS)} that includes svg")
    return formats


def save_figure(fig, path_stem, formats=None) -> list[Path]:
    """Save a matplotlib figure as ``<stem>.<format>`` for each format (atomically), then close it.

    ``formats``: default :func:`figure_formats` (PNG and SVG, or ``ROCKFILL_FIGURE_FORMATS``).
    """
    import matplotlib.pyplot as plt

    formats = figure_formats() if formats is None else formats
    stem = Path(path_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in formats:
        target = stem.with_suffix("." + fmt)
        atomic_write(target, lambda tmp, fmt=fmt: fig.savefig(tmp, format=fmt, dpi=150, bbox_inches="tight"))
        written.append(target)
    plt.close(fig)
    return written


def print_table(df: pd.DataFrame, title: str = "", console=None, float_format="{:.4g}") -> None:
    """Print a DataFrame as a rich table (numbers formatted to 4 significant digits)."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = console or Console()
    if df.shape[1] > 8 and df.shape[0] <= 8:
        # wide and short (one row per size class, per test): quantities down, items across
        first = df.columns[0]
        df = df.set_index(first).T.reset_index().rename(columns={"index": str(first)})
    table = Table(title=escape(title) if title else None, show_lines=False)
    for col in df.columns:
        table.add_column(escape(str(col)), justify="right" if pd.api.types.is_numeric_dtype(df[col]) else "left")
    for row in df.itertuples(index=False):
        cells = []
        for v in row:
            if isinstance(v, (float, np.floating)):
                cells.append("" if np.isnan(v) else float_format.format(v))
            else:
                cells.append(escape(str(v)))
        table.add_row(*cells)
    console.print(table)
