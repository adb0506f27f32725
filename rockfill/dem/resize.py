"""Change spheres and materials of a running scene in place (additive hook for breakage).

* :func:`resize_spheres` — new radius (and mass, inertia) for some spheres, e.g. fragments
  growing to full size (expanding-fragment method); their contacts get new parameters.
* :func:`set_material` — replace a material, e.g. friction restored after a frictionless
  deposition; the touching contacts of the spheres and walls using it are re-mixed.
* :func:`density_scaled_masses` — masses raised so that every sphere's P-wave critical step
  reaches a target (YADE ``NewtonIntegrator.densityScaling``; see its Notes).

Shear-force histories are kept; the candidate lists are rebuilt before the next step
(a larger sphere can touch a pair the Verlet skin did not list).
"""

from __future__ import annotations

import math

import numpy as np

from rockfill.dem.kernels.remix import remix_pairs, remix_walls
from rockfill.dem.materials import Material, pack_materials
from rockfill.dem.portable import cube
from rockfill.errors import InputError


def _remix(scene, flag: np.ndarray) -> None:
    p = scene.particles
    c, w = scene.pairs, scene.wall_pairs
    if c.m:
        remix_pairs(scene.law, p.radius, p.mass, p.material, scene._mats, c.i, c.j, c.real, c.params, flag)
    if w.m:
        remix_walls(scene.law, p.radius, p.mass, p.material, scene._mats, scene.wall_arrays.material, w.i, w.j,
                    w.real, w.params, flag)


def resize_spheres(scene, rows, radius, *, mass=None) -> None:
    """Set the radius [m] (and mass [kg]) of spheres ``rows`` of ``scene``.

    Parameters
    ----------
    scene : Scene
    rows : array_like of int
        Row indices of ``scene.particles``.
    radius : float or array_like
        New radii [m], > 0.
    mass : float or array_like, optional
        New masses [kg]; default the material density times the new sphere volume.
        Inertia becomes ``2/5 m R²``.

    Notes
    -----
    Contacts of these spheres keep their shear history; their parameters (stiffness from
    ``R*``, effective mass) are re-mixed as if created now. A time step not fixed by the user
    is recomputed.
    """
    p = scene.particles
    rows = np.atleast_1d(np.asarray(rows, np.int64))
    if rows.size == 0:
        return
    if rows.min() < 0 or rows.max() >= p.n:
        raise InputError("row out of range", source="resize_spheres", field="rows", value=int(rows.max()),
                         allowed=f"0..{p.n - 1}")
    r = np.broadcast_to(np.asarray(radius, float), rows.shape).copy()
    if not np.all(np.isfinite(r) & (r > 0)):
        raise InputError("must be > 0", source="resize_spheres", field="radius", value=float(r.min()))
    if mass is None:
        m = scene._mats[p.material[rows], 2] * 4.0 / 3.0 * math.pi * cube(r)
    else:
        m = np.broadcast_to(np.asarray(mass, float), rows.shape).copy()
        if not np.all(np.isfinite(m) & (m > 0)):
            raise InputError("must be > 0", source="resize_spheres", field="mass", value=float(m.min()))
    p.radius[rows] = r
    p.mass[rows] = m
    p.inertia[rows] = 0.4 * m * r * r
    flag = np.zeros(p.n, np.uint8)
    flag[rows] = 1
    _remix(scene, flag)
    scene._bodies_changed()


def set_material(scene, index: int, material: Material) -> None:
    """Replace material ``index`` of ``scene``; touching contacts that use it are re-mixed."""
    if not isinstance(material, Material):
        raise InputError("not a Material", source="set_material", field="material", value=type(material).__name__)
    if not 0 <= int(index) < len(scene.materials):
        raise InputError("no such material", source="set_material", field="index", value=index,
                         allowed=f"0..{len(scene.materials) - 1}")
    scene.materials[int(index)] = material
    scene._mats = pack_materials(scene.materials)
    p = scene.particles
    flag = (p.material == int(index)).astype(np.uint8)
    walls_using = np.flatnonzero(scene.wall_arrays.material == int(index))
    if walls_using.size and scene.wall_pairs.m:
        on_wall = np.isin(scene.wall_pairs.j, walls_using)
        flag[scene.wall_pairs.i[on_wall]] = 1
        # sphere-sphere contacts of those spheres are re-mixed too: harmless, same result
    _remix(scene, flag)


def density_scaled_masses(radius, density, young, dt_target: float, safety: float = 1.0) -> np.ndarray:
    """Masses [kg] for which every sphere's P-wave step ``R sqrt(ρ'/E)`` is ≥ ``dt_target/safety``.

    Parameters
    ----------
    radius : array_like
        Radii [m].
    density : float or array_like
        True solid density [kg/m³].
    young : float or array_like
        Young's modulus [Pa].
    dt_target : float
        Time step to be run [s].
    safety : float
        Safety factor of the run's time step on the P-wave step (``dt = safety·dt_P``).

    Returns
    -------
    ndarray
        ``V max(ρ, E (dt_target/(safety R))²)``: a sphere is never made lighter.

    Notes
    -----
    YADE's ``NewtonIntegrator.densityScaling`` with ``GlobalStiffnessTimeStepper.targetDt``
    scales each body's inertia so that its own critical step equals the target. Here the
    estimate is the P-wave step (as the scene uses) and the mass is only raised: spheres
    whose critical step already exceeds the target keep their true mass, so gravity and the
    dynamics of the coarse skeleton are untouched. Inertial (not gravitational) mass is
    what changes; a run is quasi-static only if the kinetic energy stays small.
    """
    r = np.asarray(radius, float)
    if not np.all(np.isfinite(r) & (r > 0)):
        raise InputError("radius must be > 0", source="density_scaled_masses", field="radius")
    for name, v in (("dt_target", dt_target), ("safety", safety)):
        if not (math.isfinite(v) and v > 0):
            raise InputError("must be > 0", source="density_scaled_masses", field=name, value=v)
    rho = np.broadcast_to(np.asarray(density, float), r.shape)
    e = np.broadcast_to(np.asarray(young, float), r.shape)
    rho_needed = e * (dt_target / (safety * r)) ** 2
    return 4.0 / 3.0 * math.pi * cube(r) * np.maximum(rho, rho_needed)
