"""Drained triaxial compression tests: strength and deformation indexes and their size trends.

A :class:`~rockfill.records.TriaxialRecord` (read from a lab table by
:func:`read_triaxial_records` or returned by a virtual test) gives the indexes of thesis
Ch. III §5.3–5.5 through :func:`triaxial_indexes`: failure after ASTM D7181, the mobilised
friction angle, the secant modulus ``E_1``, the bulk modulus ``K_1``, and the stress ratios
``M_f`` (failure) and ``M_d`` (phase transformation). A set of tests gives the size-effect fits:
linear in ``d_M`` for each ``σ_3`` (:func:`fit_size_trend`) and the two-level fits of
Eqs. III.4, III.5 and III.9 (:func:`fit_two_level_trend`).

All quantities are SI ([Pa], [m], strains as fractions, compression positive).

Modules (the lab room, triaxial tests; each imports only those above it):

- :mod:`.reader`: :func:`read_triaxial_records`, :func:`triaxial_records_table`;
- :mod:`.stress`: :func:`friction_angle`, :func:`stress_ratio`;
- :mod:`.analysis`: :class:`TriaxialIndexes`, :func:`triaxial_indexes`, table and curves;
- :mod:`.trends`: :class:`SizeTrendFit`, :class:`TwoLevelFit` and their fits;
- this module: every name above re-exported.
"""

from __future__ import annotations

# re-exported: every name below was defined here before the split
from rockfill.lab.triaxial.analysis import (
    _TABLE, FAILURE_STRAIN_LIMIT, MODULUS_STRAIN, TriaxialIndexes, _failure_point, _phase_transformation,
    _record_iv, plot_triaxial_curves, tabulate_triaxial_indexes, triaxial_indexes)
from rockfill.lab.triaxial.reader import _COLUMNS, read_triaxial_records, triaxial_records_table
from rockfill.lab.triaxial.stress import friction_angle, stress_ratio
from rockfill.lab.triaxial.trends import (
    ATMOSPHERIC_PRESSURE, REFERENCE_SIZE, SizeTrendFit, TwoLevelFit, _line_fit, fit_index_size_trend,
    fit_size_trend, fit_two_level_trend)

__all__ = ["ATMOSPHERIC_PRESSURE", "REFERENCE_SIZE", "FAILURE_STRAIN_LIMIT", "MODULUS_STRAIN",
           "read_triaxial_records", "triaxial_records_table", "friction_angle", "stress_ratio", "TriaxialIndexes",
           "triaxial_indexes", "tabulate_triaxial_indexes", "plot_triaxial_curves", "SizeTrendFit", "fit_size_trend",
           "fit_index_size_trend", "TwoLevelFit", "fit_two_level_trend"]
