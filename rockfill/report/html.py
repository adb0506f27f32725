"""A self-contained HTML report per study: headings, short texts, tables and figures.

Figures are linked by relative path (the SVG next to the report), tables rendered by pandas.
Written atomically.
"""

from __future__ import annotations

import html
import os
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from rockfill.atomic import atomic_write_text

_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;color:#222}
h1{border-bottom:2px solid #444} h2{margin-top:2em;border-bottom:1px solid #bbb}
table{border-collapse:collapse;font-size:0.9em;margin:1em 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right} th{background:#eee}
figure{display:inline-block;margin:0.5em;max-width:48%} figure img{max-width:100%}
.note{color:#666;font-size:0.9em}
"""


@dataclass
class Section:
    """One section of a report."""

    heading: str
    text: str = ""
    tables: list[tuple[str, pd.DataFrame]] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)


def write_html_report(path, title: str, sections: list[Section], note: str = "") -> Path:
    """Write ``sections`` as one HTML page at ``path``; figure paths are made relative to it."""
    path = Path(path)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1>"]
    if note:
        parts.append(f"<p class='note'>{html.escape(note)}</p>")
    for sec in sections:
        parts.append(f"<h2>{html.escape(sec.heading)}</h2>")
        if sec.text:
            parts.append(f"<p>{html.escape(sec.text)}</p>")
        for caption, df in sec.tables:
            parts.append(f"<h3>{html.escape(caption)}</h3>")
            parts.append(df.to_html(index=False, float_format=lambda v: f"{v:.4g}", na_rep="", border=0))
        for fig in sec.figures:
            rel = os.path.relpath(Path(fig), path.parent)
            parts.append(f"<figure><img src='{html.escape(rel)}' alt='{html.escape(Path(fig).stem)}'>"
                         f"<figcaption>{html.escape(Path(fig).stem)}</figcaption></figure>")
    parts.append("</body></html>\n")
    return atomic_write_text(path, "\n".join(parts))


def summary_table(summary: dict) -> pd.DataFrame:
    """A run's summary as a two-column table (``quantity``, ``value``) for a page; nested values left out."""
    rows = [(str(k), v) for k, v in summary.items() if not isinstance(v, (dict, list, tuple))]
    return pd.DataFrame(rows, columns=["quantity", "value"]).astype({"value": object})


def write_run_page(path, title: str, summary: dict, figures, note: str = "") -> Path:
    """The page of one run: its summary (:func:`summary_table`, SI units) and its figures (the SVGs)."""
    figs = [Path(f) for f in figures if Path(f).suffix == ".svg"]
    return write_html_report(path, title, [Section("Result", tables=[("summary (SI units)", summary_table(summary))],
                                                   figures=figs)], note=note)
