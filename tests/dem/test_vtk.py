"""VTK frames, .pvd collections and crash-safe CSV time series (SPEC B7 output)."""

import os
import signal
import subprocess
import sys
import textwrap

import meshio
import numpy as np
import pytest

from rockfill.dem.io import timeseries as ts
from rockfill.dem.io import vtk
from rockfill.errors import InputError


def test_particles_vtu_round_trip_fields(tmp_path):
    rng = np.random.default_rng(7)
    n = 50
    pos = rng.uniform(0, 0.04, (n, 3))
    rad = rng.uniform(1e-3, 4e-3, n)
    vel = rng.normal(size=(n, 3))
    stress = rng.normal(size=(n, 3, 3)) * 1e6
    broken = rng.random(n) < 0.3
    cn = rng.integers(0, 9, n)
    out = vtk.write_particles_vtu(tmp_path / "p", pos, rad, velocities=vel,
                                  fields={"stress": stress, "broken": broken, "cn": cn})
    assert out.name == "p.vtu"
    mesh = meshio.read(out)
    np.testing.assert_array_equal(mesh.points, pos)
    assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == n
    np.testing.assert_array_equal(mesh.point_data["radius"], rad)
    np.testing.assert_array_equal(mesh.point_data["velocity"], vel)
    np.testing.assert_array_equal(mesh.point_data["stress"].reshape(n, 3, 3), stress)
    np.testing.assert_array_equal(mesh.point_data["broken"], broken.astype(np.uint8))
    np.testing.assert_array_equal(mesh.point_data["cn"], cn)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp left
    with pytest.raises(InputError, match="one entry per item"):
        vtk.write_particles_vtu(tmp_path / "q.vtu", pos, rad, fields={"x": np.ones(n - 1)})


def test_wall_surfaces_geometry_and_fields(tmp_path):
    plane = vtk.plane_surface([0, 0, 0], [0, 0, 1], 0.1)
    disc = vtk.disc_surface([0, 0, 0.08], [0, 0, -1], 0.02, n_segments=64)
    cyl = vtk.cylinder_surface([0, 0, 0.04], [0, 0, 1], 0.02, 0.08, n_segments=64, capped=True)
    # points lie where they should: plane z = 0, disc rim at r = 0.02, cylinder side r = 0.02
    assert np.allclose(plane.points[:, 2], 0) and np.ptp(plane.points[:, 0]) == pytest.approx(0.1)
    np.testing.assert_allclose(np.hypot(*disc.points[1:, :2].T), 0.02)
    np.testing.assert_allclose(np.hypot(*cyl.points[:128, :2].T), 0.02)
    # triangulated side area → 2π r h as the polygon is refined (inscribed 64-gon)
    p = cyl.points[cyl.triangles[:128]]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    assert area == pytest.approx(64 * np.sin(np.pi / 64) / np.pi * 2 * np.pi * 0.02 * 0.08)
    force = np.array([[0, 0, 10.0], [0, 0, -10.0], [0, 0, 0.0]])
    out = vtk.write_walls_vtu(tmp_path / "walls.vtu", [plane, disc, cyl], fields={"force": force})
    mesh = meshio.read(out)
    wid = mesh.cell_data["wall_id"][0]
    np.testing.assert_array_equal(np.bincount(wid), [2, 64, 4 * 64])
    np.testing.assert_array_equal(mesh.cell_data["force"][0], force[wid])


def test_slice_bands_stack_into_one_surface_and_skip_empty_slices(tmp_path):
    # squares of side a then b, a slice with no polygon, then a square again: two bands joined by
    # a flat strip (the ring between the squares), and a lone band above the gap
    a, b = 0.02, 0.03
    square = lambda side: 0.5 * side * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])  # noqa: E731
    z = np.array([0.0, 0.01, 0.025, 0.03, 0.04])
    rings = np.stack([square(a), square(b), np.full((4, 2), np.nan), square(a)])
    surf = vtk.slice_bands_surface(z, rings)
    p = surf.points[surf.triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    assert len(surf.points) == 3 * 8 and len(surf.triangles) == 3 * 8 + 8
    assert area == pytest.approx(4 * a * 0.01 + 4 * b * 0.015 + (b * b - a * a) + 4 * a * 0.01, rel=1e-12)
    assert set(np.round(surf.points[:, 2], 12)) == {0.0, 0.01, 0.025, 0.03, 0.04}
    mesh = meshio.read(vtk.write_walls_vtu(tmp_path / "m.vtu", [surf]))
    assert len(mesh.cells_dict["triangle"]) == len(surf.triangles)
    with pytest.raises(InputError, match="z_edges"):
        vtk.slice_bands_surface(z[::-1], rings)
    with pytest.raises(InputError, match="rings"):
        vtk.slice_bands_surface(z, rings[:, :2])
    with pytest.raises(InputError, match="finite"):
        vtk.slice_bands_surface(z[:2], np.full((1, 4, 2), np.nan))


def test_series_pvd_lists_frames_and_resumes(tmp_path):
    pos = np.array([[0.0, 0, 0], [1, 0, 0]])
    walls = [vtk.plane_surface([0, 0, -0.5], [0, 0, 1], 3.0)]
    w = vtk.VtkSeriesWriter(tmp_path / "out", prefix="run")
    for k in range(3):
        w.write(1e-3 * k, pos + k, [0.5, 0.5], walls=walls if k != 1 else None)
    frames = vtk.read_pvd(tmp_path / "out" / "run.pvd")
    assert [(t, f.name, part) for t, f, part in frames] == [
        (0.0, "run_particles_000000.vtu", 0), (0.0, "run_walls_000000.vtu", 1),
        (1e-3, "run_particles_000001.vtu", 0),
        (2e-3, "run_particles_000002.vtu", 0), (2e-3, "run_walls_000002.vtu", 1)]
    assert all(f.exists() for _, f, _ in frames)
    np.testing.assert_array_equal(meshio.read(frames[3][1]).points, pos + 2)
    with pytest.raises(InputError, match="not decrease"):
        w.write(0.0, pos, [0.5, 0.5])
    # a restart from the checkpoint at t = 1 ms rewrites the later frames
    w2 = vtk.VtkSeriesWriter(tmp_path / "out", prefix="run", resume=True)
    assert len(w2.frames) == 5
    w2.truncate_after(1e-3)
    w2.write(2e-3, pos * 7, [0.5, 0.5])
    frames = vtk.read_pvd(tmp_path / "out" / "run.pvd")
    assert [t for t, _, _ in frames] == [0.0, 0.0, 1e-3, 2e-3]
    np.testing.assert_array_equal(meshio.read(frames[-1][1]).points, pos * 7)


def test_contacts_are_lines_between_centres_with_their_forces(tmp_path):
    pos = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    i, j = np.array([0, 0, 2]), np.array([1, 2, 3])
    fn = np.array([3.0, 1.5, 0.25])
    out = vtk.write_contacts_vtu(tmp_path / "c", pos, i, j, fields={"normal_force": fn, "strong": fn > fn.mean()})
    m = meshio.read(out)
    np.testing.assert_array_equal(m.points, pos)
    np.testing.assert_array_equal(m.cells_dict["line"], np.column_stack([i, j]))
    np.testing.assert_array_equal(m.cell_data["normal_force"][0], fn)
    np.testing.assert_array_equal(m.cell_data["strong"][0], [1, 0, 0])
    with pytest.raises(InputError, match="no contacts"):
        vtk.write_contacts_vtu(tmp_path / "e.vtu", pos, [], [])
    with pytest.raises(InputError, match="not there"):
        vtk.write_contacts_vtu(tmp_path / "bad", pos, [0], [4])
    with pytest.raises(InputError, match="one entry per"):
        vtk.write_contacts_vtu(tmp_path / "bad", pos, [0, 1], [2], fields={"normal_force": [1.0, 2.0]})
    # in a series the contacts are part 2 of a frame
    w = vtk.VtkSeriesWriter(tmp_path / "out", prefix="run")
    w.write(0.0, pos, np.full(4, 0.5), contacts=(i, j), contact_fields={"normal_force": fn})
    w.write(1.0, pos, np.full(4, 0.5), contacts=(i[:0], j[:0]), contact_fields={"normal_force": fn[:0]})
    assert [(f.name, part) for _, f, part in vtk.read_pvd(w.pvd)] == [
        ("run_particles_000000.vtu", 0), ("run_contacts_000000.vtu", 2), ("run_particles_000001.vtu", 0)]


def test_timeseries_round_trip_exact(tmp_path):
    f = tmp_path / "ts.csv"
    cols = ["time [s]", "force [N]", "broken", "label"]
    with ts.TimeSeriesWriter(f, cols) as w:
        w.append(0.1, 1 / 3, 0, "a")
        w.append(**{"time [s]": 0.2, "force [N]": np.float64(np.pi), "broken": 5, "label": "b"})
        w.append({"time [s]": 0.3, "force [N]": float("nan"), "broken": True, "label": "c"})
        with pytest.raises(InputError, match="every column"):
            w.append(time=1.0)
        with pytest.raises(InputError, match="wrong number"):
            w.append(1.0, 2.0)
    df = ts.read_timeseries(f)
    assert list(df.columns) == cols
    assert df["force [N]"].iloc[0] == 1 / 3 and df["force [N]"].iloc[1] == np.pi
    assert np.isnan(df["force [N]"].iloc[2])
    assert df["broken"].tolist() == [0, 5, 1]
    with pytest.raises(InputError, match="other columns"):
        ts.TimeSeriesWriter(f, ["time [s]"], append=True)


def test_timeseries_rows_survive_a_killed_run(tmp_path):
    f = tmp_path / "killed.csv"
    # a process that writes rows, leaves half a line as if killed mid-write, then dies hard
    script = textwrap.dedent(f"""
        import os, signal
        from rockfill.dem.io.timeseries import TimeSeriesWriter
        w = TimeSeriesWriter({str(f)!r}, ["step", "energy [J]"])
        for k in range(200):
            w.append(k, 0.5 * k)
        os.write(w._fd, b"200,1")
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    df = ts.read_timeseries(f)
    assert df["step"].tolist() == list(range(200))
    np.testing.assert_array_equal(df["energy [J]"], 0.5 * np.arange(200))
    # the restart continues the file: the torn line is cut, duplicates of re-run steps dropped
    with ts.TimeSeriesWriter(f, ["step", "energy [J]"], append=True) as w:
        for k in range(190, 205):
            w.append(k, 0.5 * k)
    df = ts.read_timeseries(f, drop_duplicates_on="step")
    assert df["step"].tolist() == list(range(205))


def test_timeseries_unclosed_writer_is_readable(tmp_path):
    f = tmp_path / "open.csv"
    w = ts.TimeSeriesWriter(f, ["t"], fsync=False)
    w.append(1.0)
    w.append(2.0)
    assert ts.read_timeseries(f)["t"].tolist() == [1.0, 2.0]  # not closed yet
    w.close()
    with pytest.raises(InputError, match="closed"):
        w.append(3.0)
    assert not os.path.exists(tmp_path / f".open.csv.{os.getpid()}.tmp")
