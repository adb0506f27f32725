"""Records written as the lab's tables read back as the same records (crushing, compression, triaxial).

A simulated test's record is written in the layout its lab reader reads, with SI units in the
headers, so ``rockfill lab …`` analyses it as a measured one; written at full precision, the
round trip gives the records back bit for bit.
"""

import numpy as np
import pytest

from rockfill.lab.compression import compression_records_table, read_compression_records
from rockfill.lab.crushing import crushing_records_table, read_crushing_records
from rockfill.lab.triaxial import read_triaxial_records, triaxial_records_table
from rockfill.records import CompressionRecord, CrushingRecord, TriaxialRecord
from rockfill.report.output import write_csv


def _round_trip(table, reader, path):
    write_csv(path, table, float_format="%.17g")
    return reader(path)


def test_crushing_records_round_trip_through_the_lab_table(tmp_path):
    rng = np.random.default_rng(3)
    recs = [CrushingRecord(f"p{k}", rng.uniform(5e-3, 9e-3), np.cumsum(rng.uniform(0, 1e-5, 40)),
                           rng.uniform(0, 900.0, 40), size_class=c, origin="simulation")
            for k, c in enumerate(("5-10 mm", "5-10 mm", "10-20 mm"))]
    table = crushing_records_table(recs)
    assert list(table.columns) == ["particle_id", "size_class", "diameter [m]", "displacement [m]", "force [N]"]
    back = _round_trip(table, read_crushing_records, tmp_path / "crush.csv")
    assert [r.particle_id for r in back] == ["p0", "p1", "p2"]
    for a, b in zip(recs, back):
        assert (b.size_class, b.diameter) == (a.size_class, a.diameter)
        assert np.array_equal(b.displacement, a.displacement) and np.array_equal(b.force, a.force)


def test_compression_records_round_trip_through_the_lab_table(tmp_path):
    s = np.geomspace(30e3, 16e6, 25)
    recs = [CompressionRecord("dn2.5", s, 0.8 * (s / s[0]) ** -0.1, origin="simulation"),
            CompressionRecord("dn10", s[:12], 0.85 - 0.01 * np.arange(12), origin="simulation")]
    table = compression_records_table(recs)
    assert list(table.columns) == ["test_id", "vertical_stress [Pa]", "void_ratio", "vertical_strain [-]"]
    back = _round_trip(table, read_compression_records, tmp_path / "ncl.csv")
    assert [r.test_id for r in back] == ["dn2.5", "dn10"]
    for a, b in zip(recs, back):
        for name in ("vertical_stress", "void_ratio", "vertical_strain"):
            assert np.array_equal(getattr(b, name), getattr(a, name)), name


def test_triaxial_records_round_trip_through_the_lab_table(tmp_path):
    eps = np.linspace(0.0, 0.15, 31)
    recs = [TriaxialRecord(f"t{k}", eps, s3 * 2.5 * (1 - np.exp(-40 * eps)), 0.01 * np.sin(20 * eps) - 0.05 * eps,
                           s3, max_size=d, origin="simulation")
            for k, (s3, d) in enumerate(((300e3, 10.3e-3), (1e6, 2.8e-3)))]
    table = triaxial_records_table(recs)
    assert list(table.columns) == ["test_id", "d_max [m]", "sigma3 [Pa]", "axial_strain [-]",
                                   "deviatoric_stress [Pa]", "volumetric_strain [-]"]
    back = _round_trip(table, read_triaxial_records, tmp_path / "tx.csv")
    assert [r.test_id for r in back] == ["t0", "t1"]
    for a, b in zip(recs, back):
        assert (b.confining_stress, b.max_size) == (a.confining_stress, a.max_size)
        for name in ("axial_strain", "deviatoric_stress", "volumetric_strain"):
            assert np.array_equal(getattr(b, name), getattr(a, name)), name


@pytest.mark.parametrize("make, record", [
    (crushing_records_table, CrushingRecord("p", 5e-3, [0.0, 1e-5], [0.0, 10.0])),
    (compression_records_table, CompressionRecord("c", [1e5, 2e5, 4e5], [0.8, 0.79, 0.77])),
    (triaxial_records_table, TriaxialRecord("t", [0.0, 0.01, 0.02], [0.0, 1e5, 2e5], [0.0, 0.001, 0.0], 3e5, 0.01)),
])
def test_no_records_make_an_empty_table_with_the_same_columns(make, record):
    table = make([])
    assert len(table) == 0 and list(table.columns) == list(make([record]).columns)
