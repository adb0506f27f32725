"""VTK output of spheres and walls for ParaView (SPEC B7), written with meshio.

* Spheres: an unstructured grid (``.vtu``) of vertex cells, with point data ``radius``,
  ``velocity`` and any per-particle fields (scalars, 3-vectors, 3×3 tensors stored as
  9 components, which ParaView shows as tensors). In ParaView, render with the
  *Point Gaussian* representation scaled by ``radius`` or a *Glyph* filter (sphere,
  scale by ``radius``, scale factor 2).
* Walls: triangulated surfaces (``.vtu``, triangle cells) with cell data ``wall_id`` and
  optional per-wall fields; planes are square patches, discs triangle fans, cylinders
  open or capped tubes, a flexible membrane a stack of bands round its slices' hulls.
* Contacts: an unstructured grid of line cells from centre to centre (the force network),
  with cell data such as the normal force; colour or scale the lines by it (*Tube* filter,
  radius by ``normal_force``).
* A ``.pvd`` collection lists the frames with their times (particles part 0, walls part 1,
  contacts part 2).

Every file is written to a temporary name in the same folder and moved into place with
:func:`os.replace`, so a killed run leaves either the old file or the new one.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rockfill.atomic import atomic_write
from rockfill.errors import InputError

__all__ = [
    "Surface",
    "plane_surface",
    "disc_surface",
    "cylinder_surface",
    "slice_bands_surface",
    "write_particles_vtu",
    "write_walls_vtu",
    "write_contacts_vtu",
    "write_pvd",
    "read_pvd",
    "VtkSeriesWriter",
]


@dataclass(frozen=True)
class Surface:
    """A triangulated wall surface.

    Attributes
    ----------
    points : ndarray (P, 3)
        Vertices [m].
    triangles : ndarray (T, 3) of int
        Vertex indices of each triangle.
    """

    points: np.ndarray
    triangles: np.ndarray


def _vec3(x, name):
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise InputError(f"{name} must be 3 finite numbers", field=name, value=a.tolist())
    return a


def _positive(x, name):
    x = float(x)
    if not np.isfinite(x) or x <= 0:
        raise InputError(f"{name} must be > 0", field=name, value=x)
    return x


def _segments(n):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
        raise InputError("n_segments must be an integer >= 3", field="n_segments", value=n)
    return int(n)


def _frame(normal):
    """Two unit vectors spanning the plane normal to ``normal``."""
    n = normal / np.linalg.norm(normal)
    helper = np.eye(3)[np.argmin(np.abs(n))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return n, u, np.cross(n, u)


def _unit(x, name):
    v = _vec3(x, name)
    if np.linalg.norm(v) == 0:
        raise InputError(f"{name} must not be zero", field=name, value=v.tolist())
    return v


def plane_surface(point, normal, size) -> Surface:
    """Square patch (side ``size`` [m]) of the infinite plane through ``point`` with ``normal``."""
    p = _vec3(point, "point")
    _, u, v = _frame(_unit(normal, "normal"))
    h = 0.5 * _positive(size, "size")
    pts = np.array([p + h * (a * u + b * v) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    return Surface(pts, np.array([[0, 1, 2], [0, 2, 3]]))


def disc_surface(center, normal, radius, n_segments=48) -> Surface:
    """Disc (platen) of ``radius`` [m] as a triangle fan around ``center``."""
    c = _vec3(center, "center")
    _, u, v = _frame(_unit(normal, "normal"))
    r = _positive(radius, "radius")
    n = _segments(n_segments)
    t = 2 * np.pi * np.arange(n) / n
    rim = c + r * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)
    k = np.arange(n)
    tri = np.column_stack([np.zeros(n, int), 1 + k, 1 + (k + 1) % n])
    return Surface(np.vstack([c, rim]), tri)


def cylinder_surface(center, axis, radius, height, n_segments=48, capped=False) -> Surface:
    """Cylinder side wall (and end discs if ``capped``), ``center`` at mid-height [m]."""
    c = _vec3(center, "center")
    a, u, v = _frame(_unit(axis, "axis"))
    r = _positive(radius, "radius")
    h = _positive(height, "height")
    n = _segments(n_segments)
    t = 2 * np.pi * np.arange(n) / n
    ring = r * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)
    bottom = c - 0.5 * h * a + ring
    top = c + 0.5 * h * a + ring
    k = np.arange(n)
    k1 = (k + 1) % n
    tri = np.vstack([np.column_stack([k, k1, n + k1]), np.column_stack([k, n + k1, n + k])])
    pts = np.vstack([bottom, top])
    if capped:
        centres = np.array([c - 0.5 * h * a, c + 0.5 * h * a])
        cb, ct = 2 * n, 2 * n + 1
        tri = np.vstack([tri, np.column_stack([np.full(n, cb), k1, k]),
                         np.column_stack([np.full(n, ct), n + k, n + k1])])
        pts = np.vstack([pts, centres])
    return Surface(pts, tri)


def slice_bands_surface(z_edges, rings) -> Surface:
    """A surface stacked from horizontal slices, each an upright band round its own polygon.

    Slice ``k`` is the prism side over ``rings[k]`` from ``z_edges[k]`` to ``z_edges[k+1]``;
    a flat strip joins the top of each band to the bottom of the next, point ``j`` to point
    ``j``, so that the stack is one surface without gaps (as a flexible membrane of slices,
    :meth:`rockfill.dem.membrane.FlexibleMembrane.outline`, stands round a sample).

    Parameters
    ----------
    z_edges : array_like (n_z + 1,)
        The slices' bounds [m], increasing.
    rings : array_like (n_z, P, 2)
        Each slice's closed polygon (x, y) [m], P ≥ 3 points; a slice whose points are not all
        finite is left out, and no strip joins across it.

    Returns
    -------
    Surface
    """
    z = np.asarray(z_edges, dtype=float)
    r = np.asarray(rings, dtype=float)
    if r.ndim != 3 or r.shape[2] != 2 or r.shape[1] < 3:
        raise InputError("rings must be (n_z, P, 2) with P >= 3", field="rings", value=r.shape)
    if z.shape != (r.shape[0] + 1,) or not np.all(np.isfinite(z)) or not np.all(np.diff(z) > 0):
        raise InputError("z_edges must be n_z + 1 increasing finite heights", field="z_edges",
                         value=z.shape, allowed=f"({r.shape[0] + 1},), increasing")
    n_pts = r.shape[1]
    k = np.arange(n_pts)
    k1 = (k + 1) % n_pts

    def strip(lo, hi):  # two rings of n_pts points from vertex lo and hi on, joined j to j
        return np.vstack([np.column_stack([lo + k, lo + k1, hi + k1]), np.column_stack([lo + k, hi + k1, hi + k])])

    pts, tri, prev_top = [], [], None
    for s in range(r.shape[0]):
        if not np.all(np.isfinite(r[s])):
            prev_top = None
            continue
        base = 2 * n_pts * len(pts)
        ring = r[s]
        pts.append(np.vstack([np.column_stack([ring, np.full(n_pts, z[s])]),
                              np.column_stack([ring, np.full(n_pts, z[s + 1])])]))
        tri.append(strip(base, base + n_pts))
        if prev_top is not None:
            tri.append(strip(prev_top, base))
        prev_top = base + n_pts
    if not pts:
        raise InputError("no slice has a finite polygon", field="rings", value=r.shape)
    return Surface(np.vstack(pts), np.vstack(tri))


def _field_array(name, values, n):
    a = np.asarray(values)
    if a.dtype == bool:
        a = a.astype(np.uint8)
    if not (np.issubdtype(a.dtype, np.number)):
        raise InputError("field must be numeric", field=name, value=str(a.dtype))
    if a.ndim == 0 or a.shape[0] != n:
        raise InputError("field needs one entry per item", field=name,
                         value=a.shape, allowed=f"({n}, ...)")
    if a.ndim == 3 and a.shape[1:] == (3, 3):
        a = a.reshape(n, 9)  # VTK tensors: 9 components, row major
    elif a.ndim > 2:
        raise InputError("field must be scalar, vector or 3x3 tensor per item", field=name,
                         value=a.shape)
    # NaN is legal in VTK (an undefined value); infinities break ParaView's colour maps
    if np.issubdtype(a.dtype, np.floating) and np.isinf(a).any():
        raise InputError("field must not contain infinities", field=name)
    return np.ascontiguousarray(a)


def write_particles_vtu(path, positions, radii, *, velocities=None, fields=None) -> Path:
    """Write the spheres of one frame as a ``.vtu`` file.

    Parameters
    ----------
    path : str or Path
        Output file; the ``.vtu`` suffix is added if missing.
    positions : array_like (N, 3)
        Centres [m].
    radii : array_like (N,)
        Radii [m], stored as point data ``radius``.
    velocities : array_like (N, 3), optional
        Stored as ``velocity`` [m/s].
    fields : dict of str to array_like, optional
        Per-particle data: (N,) scalars, (N, k) vectors, (N, 3, 3) tensors (stored as
        9 components). Booleans are stored as 0/1.

    Returns
    -------
    Path
        The file written.
    """
    import meshio

    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3 or not np.isfinite(pos).all():
        raise InputError("positions must be finite with shape (n, 3)", field="positions",
                         value=pos.shape)
    n = pos.shape[0]
    data = {"radius": _field_array("radius", np.asarray(radii, dtype=float), n)}
    if velocities is not None:
        data["velocity"] = _field_array("velocity", np.asarray(velocities, dtype=float), n)
    for name, values in (fields or {}).items():
        if name in data:
            raise InputError("field name is reserved", field=name, allowed="not radius/velocity")
        data[str(name)] = _field_array(name, values, n)
    cells = [("vertex", np.arange(n, dtype=np.int64)[:, None])] if n else []
    mesh = meshio.Mesh(pos, cells, point_data=data)
    path = Path(path)
    if path.suffix != ".vtu":
        path = path.with_name(path.name + ".vtu")
    return atomic_write(path, lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))


def write_walls_vtu(path, surfaces, *, fields=None) -> Path:
    """Write wall surfaces as one ``.vtu`` of triangles with cell data ``wall_id``.

    Parameters
    ----------
    path : str or Path
        Output file (``.vtu`` added if missing).
    surfaces : sequence of Surface
        One surface per wall, in wall-index order.
    fields : dict of str to array_like, optional
        Per-wall data, (n_walls,) or (n_walls, k), e.g. the wall force [N]; copied to the
        triangles of each wall.

    Returns
    -------
    Path
    """
    import meshio

    surfaces = list(surfaces)
    if not surfaces or not all(isinstance(s, Surface) for s in surfaces):
        raise InputError("surfaces must be a non-empty list of Surface", field="surfaces",
                         value=type(surfaces).__name__)
    pts, tri, wid, offset = [], [], [], 0
    for k, s in enumerate(surfaces):
        pts.append(np.asarray(s.points, dtype=float))
        tri.append(np.asarray(s.triangles, dtype=np.int64) + offset)
        wid.append(np.full(len(s.triangles), k, dtype=np.int64))
        offset += len(s.points)
    wid = np.concatenate(wid)
    cell_data = {"wall_id": [wid]}
    for name, values in (fields or {}).items():
        if name == "wall_id":
            raise InputError("field name is reserved", field=name, allowed="not wall_id")
        per_wall = _field_array(name, values, len(surfaces))
        cell_data[str(name)] = [per_wall[wid]]
    mesh = meshio.Mesh(np.vstack(pts), [("triangle", np.vstack(tri))], cell_data=cell_data)
    path = Path(path)
    if path.suffix != ".vtu":
        path = path.with_name(path.name + ".vtu")
    return atomic_write(path, lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))


def write_contacts_vtu(path, positions, i, j, *, fields=None) -> Path:
    """Write sphere–sphere contacts as a ``.vtu`` of lines joining the two centres.

    Parameters
    ----------
    path : str or Path
        Output file (``.vtu`` added if missing).
    positions : array_like (N, 3)
        Sphere centres [m] (the points; a line joins rows ``i[k]`` and ``j[k]``).
    i, j : array_like (M,)
        Rows of the two spheres of each contact.
    fields : dict of str to array_like, optional
        Per-contact cell data, (M,) or (M, k), e.g. the normal force [N].

    Returns
    -------
    Path
    """
    import meshio

    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3 or not np.isfinite(pos).all():
        raise InputError("positions must be finite with shape (n, 3)", field="positions", value=pos.shape)
    ii, jj = np.asarray(i, dtype=np.int64).ravel(), np.asarray(j, dtype=np.int64).ravel()
    if ii.shape != jj.shape:
        raise InputError("i and j need one entry per contact", field="j", value=jj.shape, allowed=str(ii.shape))
    n = pos.shape[0]
    bad = (ii < 0) | (ii >= n) | (jj < 0) | (jj >= n)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError("contact joins a sphere that is not there", field="i, j", row=k + 1,
                         value=(int(ii[k]), int(jj[k])), allowed=f"0..{n - 1}")
    m = ii.size
    if m == 0:
        # a grid without cells is no file meshio (or every reader) takes back
        raise InputError("no contacts to write", field="i", value=0, allowed="at least one contact")
    cell_data = {str(name): [_field_array(name, values, m)] for name, values in (fields or {}).items()}
    mesh = meshio.Mesh(pos, [("line", np.column_stack([ii, jj]))], cell_data=cell_data)
    path = Path(path)
    if path.suffix != ".vtu":
        path = path.with_name(path.name + ".vtu")
    return atomic_write(path, lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))


def write_pvd(path, frames) -> Path:
    """Write a ParaView collection listing the frames of a time series.

    Parameters
    ----------
    path : str or Path
        The ``.pvd`` file.
    frames : iterable of (time, file, part)
        Time [s], data file (absolute, or relative to the ``.pvd`` folder) and part number
        (0 particles, 1 walls by convention).

    Returns
    -------
    Path
    """
    path = Path(path)
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for time, file, part in frames:
        time = float(time)
        if not np.isfinite(time):
            raise InputError("frame time must be finite", field="time", value=time)
        file = Path(file)
        rel = os.path.relpath(file, path.parent) if file.is_absolute() else str(file)
        ET.SubElement(coll, "DataSet", timestep=repr(time), group="", part=str(int(part)),
                      file=Path(rel).as_posix())
    ET.indent(root)
    text = '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def read_pvd(path) -> list[tuple[float, Path, int]]:
    """Frames of a ``.pvd`` file as ``(time, absolute file path, part)``, in file order."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InputError(f"cannot read collection: {exc}", source=path) from None
    out = []
    for ds in root.iter("DataSet"):
        out.append((float(ds.get("timestep")), (path.parent / ds.get("file")).resolve(),
                    int(ds.get("part", 0))))
    return out


class VtkSeriesWriter:
    """Frames of a simulation as ``.vtu`` files plus one ``.pvd`` kept up to date.

    Parameters
    ----------
    directory : str or Path
        Output folder (created).
    prefix : str
        File stem: ``<prefix>_particles_<k>.vtu``, ``<prefix>_walls_<k>.vtu``,
        ``<prefix>.pvd``.
    resume : bool
        Keep the frames already listed in an existing ``.pvd`` (restart from a checkpoint);
        otherwise the collection starts empty.

    Notes
    -----
    The ``.pvd`` is rewritten atomically after every frame, so a killed run leaves a valid
    collection of the frames written so far.
    """

    def __init__(self, directory, prefix="frame", *, resume=False):
        # absolute, so that frame paths stay right whatever the working directory
        self.directory = Path(directory).resolve()
        self.directory.mkdir(parents=True, exist_ok=True)
        self.prefix = str(prefix)
        self.pvd = self.directory / f"{self.prefix}.pvd"
        self._frames: list[tuple[float, Path, int]] = []
        if resume and self.pvd.exists():
            self._frames = read_pvd(self.pvd)
        self._count = sum(1 for f in self._frames if f[2] == 0)

    @property
    def frames(self) -> list[tuple[float, Path, int]]:
        """``(time, file, part)`` of the frames written so far."""
        return list(self._frames)

    def truncate_after(self, time) -> None:
        """Forget frames later than ``time`` [s] (restart from an earlier checkpoint)."""
        self._frames = [f for f in self._frames if f[0] <= float(time)]
        self._count = sum(1 for f in self._frames if f[2] == 0)
        write_pvd(self.pvd, self._frames)

    def write(self, time, positions, radii, *, velocities=None, fields=None, walls=None,
              wall_fields=None, contacts=None, contact_fields=None) -> Path:
        """Write one frame (spheres, and walls and contacts if given) and update the ``.pvd``.

        Parameters
        ----------
        time : float
            Simulation time [s]; must not decrease.
        positions, radii, velocities, fields
            As :func:`write_particles_vtu`.
        walls : sequence of Surface, optional
            Wall surfaces at this time.
        wall_fields : dict, optional
            Per-wall data, as :func:`write_walls_vtu`.
        contacts : (i, j), optional
            Sphere rows of each contact at this time (``<prefix>_contacts_<k>.vtu``, part 2; a
            frame without contacts has no such part).
        contact_fields : dict, optional
            Per-contact data, as :func:`write_contacts_vtu`.

        Returns
        -------
        Path
            The ``.pvd`` file.
        """
        time = float(time)
        if not np.isfinite(time) or (self._frames and time < self._frames[-1][0]):
            raise InputError("frame time must be finite and not decrease", field="time",
                             value=time)
        k = self._count
        new = [(time, write_particles_vtu(self.directory / f"{self.prefix}_particles_{k:06d}.vtu",
                                          positions, radii, velocities=velocities,
                                          fields=fields), 0)]
        if walls is not None:
            new.append((time, write_walls_vtu(self.directory / f"{self.prefix}_walls_{k:06d}.vtu",
                                              walls, fields=wall_fields), 1))
        if contacts is not None and len(contacts[0]):
            new.append((time, write_contacts_vtu(self.directory / f"{self.prefix}_contacts_{k:06d}.vtu",
                                                 positions, contacts[0], contacts[1], fields=contact_fields), 2))
        self._frames += new
        self._count += 1
        return write_pvd(self.pvd, self._frames)
