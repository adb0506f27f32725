"""Reader of drained triaxial tests from a lab table (CSV or Excel, units in the headers).

Room: lab, drained triaxial tests (see :mod:`.triaxial`; numpy/pandas only, never dem).
Holds :func:`read_triaxial_records`, one :class:`~rockfill.records.TriaxialRecord` per test
with one-line :class:`~rockfill.errors.InputError` for bad rows, and its inverse
:func:`triaxial_records_table`. May touch :mod:`rockfill.lab.io`, :mod:`rockfill.records`,
:mod:`rockfill.errors`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.errors import InputError
from rockfill.lab.io import Column, read_table
from rockfill.records import TriaxialRecord

__all__ = ["read_triaxial_records", "triaxial_records_table"]

_COLUMNS = [
    Column("test_id"),
    Column("d_max", "length", "mm", positive=True),
    Column("sigma3", "stress", "kPa", positive=True),
    Column("axial_strain", "strain", "%"),
    Column("deviatoric_stress", "stress", "kPa"),
    Column("volumetric_strain", "strain", "%"),
]


def triaxial_records_table(records) -> pd.DataFrame:
    """Triaxial records as the long table :func:`read_triaxial_records` reads, in SI.

    Columns ``test_id, d_max [m], sigma3 [Pa], axial_strain [-], deviatoric_stress [Pa],
    volumetric_strain [-]``, one row per reading: a virtual triaxial test written so goes
    through ``rockfill lab triaxial`` as a measured one does.
    """
    cols = ["test_id", "d_max [m]", "sigma3 [Pa]", "axial_strain [-]", "deviatoric_stress [Pa]",
            "volumetric_strain [-]"]
    parts = [pd.DataFrame(dict(zip(cols, (str(r.test_id), r.max_size, r.confining_stress, r.axial_strain,
                                          r.deviatoric_stress, r.volumetric_strain))))
             for r in records]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)


# reading

def read_triaxial_records(path) -> list[TriaxialRecord]:
    """Read drained triaxial tests from a long table (CSV or Excel), one row per reading.

    Parameters
    ----------
    path : str or Path
        Table with columns ``test_id, d_max [mm], sigma3 [kPa], axial_strain [%],
        deviatoric_stress [kPa], volumetric_strain [%]``. Units in brackets are converted;
        a header without brackets is taken in the unit shown here. Rows of one test keep
        their file order; ``volumetric_strain`` is contraction positive.

    Returns
    -------
    list of TriaxialRecord
        One per ``test_id``, in order of first appearance, in SI.

    Raises
    ------
    InputError
        Missing column, unknown unit, empty or non-finite value, non-positive ``d_max`` or
        ``sigma3``, negative or non-increasing axial strain within a test, ``d_max`` or
        ``sigma3`` changing within a test, or a test with fewer than 3 rows.
    """
    src = Path(path).name
    df = read_table(path, _COLUMNS)
    records = []
    for test_id, rows in df.groupby("test_id", sort=False):
        rownum = rows.index.to_numpy() + 1  # 1-based data rows as a spreadsheet shows them
        if len(rows) < 3:
            raise InputError("a test needs at least 3 readings", source=src, row=int(rownum[0]),
                             field="test_id", value=test_id, allowed=">= 3 rows per test")
        for name in ("d_max", "sigma3"):
            v = rows[name].to_numpy()
            bad = np.flatnonzero(~np.isclose(v, v[0], rtol=1e-9, atol=0.0))
            if bad.size:
                raise InputError(f"{name} changes within test {test_id!r}", source=src,
                                 row=int(rownum[bad[0]]), field=name, allowed="one value per test")
        eps = rows["axial_strain"].to_numpy()
        if eps[0] < 0:
            raise InputError("axial strain must be >= 0", source=src, row=int(rownum[0]),
                             field="axial_strain", value=float(eps[0] * 100), allowed=">= 0 %")
        step = np.flatnonzero(np.diff(eps) <= 0)
        if step.size:
            k = step[0] + 1
            raise InputError(f"axial strain not increasing in test {test_id!r}", source=src,
                             row=int(rownum[k]), field="axial_strain", value=float(eps[k] * 100),
                             allowed=f"> {eps[k - 1] * 100:g} % (previous row)")
        records.append(TriaxialRecord(
            test_id=str(test_id), axial_strain=eps,
            deviatoric_stress=rows["deviatoric_stress"].to_numpy(),
            volumetric_strain=rows["volumetric_strain"].to_numpy(),
            confining_stress=float(rows["sigma3"].iloc[0]), max_size=float(rows["d_max"].iloc[0]),
            origin="lab", meta={"source": src},
        ))
    return records
