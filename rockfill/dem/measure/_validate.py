"""Input checks of the measurements: body arrays, contact lists, counts and tolerances.

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`, whose docstring gives the
contact convention): pure functions of arrays, independent of the engine's state objects.
Holds the ``_<name>_iv`` helpers, each raising a one-line :class:`~rockfill.errors.InputError`
that names the array, row and value. May touch :mod:`rockfill.errors` only.
"""

from __future__ import annotations

import numpy as np

from rockfill.errors import InputError

__all__ = []


def _float_array(x, name, shape_tail, source):
    a = np.ascontiguousarray(x, dtype=float)
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail:
        want = "(n" + "".join(f", {s}" for s in shape_tail) + ")"
        raise InputError(f"{name} must have shape {want}", source=source, field=name,
                         value=a.shape)
    bad = ~np.isfinite(a)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise InputError(f"{name} must be finite", source=source, field=name, row=row + 1,
                         value=a.reshape(len(a), -1)[row].tolist())
    return a


def _bodies_iv(positions, radii, source):
    positions = _float_array(positions, "positions", (3,), source)
    radii = _float_array(radii, "radii", (), source)
    if radii.shape[0] != positions.shape[0]:
        raise InputError("radii and positions must have the same length", source=source,
                         field="radii", value=radii.shape[0], allowed=str(positions.shape[0]))
    if (radii <= 0).any():
        row = int(np.argmax(radii <= 0))
        raise InputError("radii must be > 0", source=source, field="radii", row=row + 1,
                         value=float(radii[row]))
    return positions, radii


def _index_array(x, name, m, source):
    a = np.asarray(x)
    if a.ndim != 1 or (a.size and not np.issubdtype(a.dtype, np.integer)):
        raise InputError(f"{name} must be a 1-D integer array", source=source, field=name,
                         value=f"{a.dtype}{a.shape}")
    a = np.ascontiguousarray(a, dtype=np.int64)
    if m is not None and a.shape[0] != m:
        raise InputError(f"{name} must have one entry per contact", source=source, field=name,
                         value=a.shape[0], allowed=str(m))
    return a


def _contacts_iv(n, i, j, contact_points=None, forces=None, source="contacts"):
    i = _index_array(i, "i", None, source)
    m = i.shape[0]
    j = _index_array(j, "j", m, source)
    if m:
        bad = (i < 0) | (i >= n)
        if bad.any():
            row = int(np.argmax(bad))
            raise InputError("body index out of range", source=source, field="i", row=row + 1,
                             value=int(i[row]), allowed=f"0..{n - 1}")
        bad = (j >= n) | (j == i)
        if bad.any():
            row = int(np.argmax(bad))
            raise InputError("second body index out of range or equal to i", source=source,
                             field="j", row=row + 1, value=int(j[row]),
                             allowed=f"0..{n - 1} (≠ i), or < 0 for a wall")
    out = [i, j]
    for name, value in (("contact_points", contact_points), ("forces", forces)):
        if value is None:
            continue
        a = _float_array(value, name, (3,), source)
        if a.shape[0] != m:
            raise InputError(f"{name} must have one row per contact", source=source, field=name,
                             value=a.shape[0], allowed=str(m))
        out.append(a)
    return out


def _tolerance_iv(force_tol):
    force_tol = float(force_tol)
    if not np.isfinite(force_tol) or force_tol < 0:
        raise InputError("force_tol must be >= 0", field="force_tol", value=force_tol)
    return force_tol


def _count_iv(n):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError("number of particles must be an integer >= 1", field="n", value=n)
    return int(n)
