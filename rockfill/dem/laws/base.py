"""Contact-law dispatch by parameter type (pattern "H" of the style guide).

A law is one module: a ``NamedTuple`` of law-wide parameters and three jitted functions
registered with :func:`register_law`:

``mix(law, e_a, nu_a, tan_a, r_a, e_b, nu_b, tan_b, r_b, m_eff) -> (p0, p1, p2, p3)``
    "Ip2": per-contact parameters from the two materials and radii, run once when a
    contact is created (``r_b = inf`` for a wall, ``e_b = inf`` for a rigid one).
``force(law, p0, p1, p2, p3, delta, vn, vtx, vty, vtz, dux, duy, duz, fsx, fsy, fsz)
-> (fn, fex, fey, fez, ftx, fty, ftz)``
    "Law2": normal force ``fn`` (compression positive, viscous part included), new elastic
    shear history ``fe`` and total shear force ``ft`` on body ``j``, from the overlap
    ``delta``, relative normal speed ``vn`` (of ``j`` w.r.t. ``i`` along the normal,
    negative when approaching), tangential relative velocity ``vt``, shear increment
    ``du = vt dt`` and the rotated old elastic shear force ``fs``.
``energy(law, p0, p1, p2, p3, delta, fsx, fsy, fsz) -> float``
    Elastic energy stored in the contact [J].

and how YADE's law applies the contact force to the two spheres (``lever_torque``): at the
contact point, torques ``(x_c - x_k) × f`` (``applyForceAtContactPoint``, e.g.
Law2_ScGeom_MindlinPhys_Mindlin), or with YADE's short form for spherical bodies, torques
``(R_k - δ/2) n × (-f)`` on both (Law2_ScGeom_FrictPhys_CundallStrack). The two are equal
up to rounding (``x_c = x_i + (R_i - δ/2) n``); the short form skips six loads and two
cross products per contact (8 % of the pair loop, measured on the 10k benchmark packs).

The generic loops in :mod:`rockfill.dem.kernels.forces` call the stubs :func:`law_mix`,
:func:`law_force`, :func:`law_energy`; numba picks the implementation from the type of
``law`` when it compiles the loop, so there is no branch per contact and the disk cache
works (a jitted function passed as an argument would defeat it).
"""

from __future__ import annotations

from numba.extending import overload

_REGISTRY: dict[type, tuple] = {}


def register_law(params_cls, *, mix, force, energy, lever_torque=False):
    """Make ``params_cls`` instances usable as the ``law`` argument of the force kernels.

    ``lever_torque``: torques ``(R_k - δ/2) n × (-f)`` (YADE's form for spherical bodies)
    instead of ``(x_c - x_k) × f`` at the contact point; fixed per law when a kernel compiles.
    """
    _REGISTRY[params_cls] = (mix, force, energy, bool(lever_torque))
    return params_cls


def registered_laws() -> tuple[type, ...]:
    return tuple(_REGISTRY)


def _impl(law, k):
    cls = getattr(law, "instance_class", None)
    entry = _REGISTRY.get(cls)
    return None if entry is None else entry[k]


def law_mix(law, e_a, nu_a, tan_a, r_a, e_b, nu_b, tan_b, r_b, m_eff):
    raise NotImplementedError("law_mix is only callable from jitted code")


def law_force(law, p0, p1, p2, p3, delta, vn, vtx, vty, vtz, dux, duy, duz, fsx, fsy, fsz):
    raise NotImplementedError("law_force is only callable from jitted code")


def law_energy(law, p0, p1, p2, p3, delta, fsx, fsy, fsz):
    raise NotImplementedError("law_energy is only callable from jitted code")


def law_lever_torque(law):
    raise NotImplementedError("law_lever_torque is only callable from jitted code")


@overload(law_mix, inline="always")
def _ov_mix(law, e_a, nu_a, tan_a, r_a, e_b, nu_b, tan_b, r_b, m_eff):
    f = _impl(law, 0)
    if f is None:
        return None

    def impl(law, e_a, nu_a, tan_a, r_a, e_b, nu_b, tan_b, r_b, m_eff):
        return f(law, e_a, nu_a, tan_a, r_a, e_b, nu_b, tan_b, r_b, m_eff)

    return impl


@overload(law_force, inline="always")
def _ov_force(law, p0, p1, p2, p3, delta, vn, vtx, vty, vtz, dux, duy, duz, fsx, fsy, fsz):
    f = _impl(law, 1)
    if f is None:
        return None

    def impl(law, p0, p1, p2, p3, delta, vn, vtx, vty, vtz, dux, duy, duz, fsx, fsy, fsz):
        return f(law, p0, p1, p2, p3, delta, vn, vtx, vty, vtz, dux, duy, duz, fsx, fsy, fsz)

    return impl


@overload(law_energy, inline="always")
def _ov_energy(law, p0, p1, p2, p3, delta, fsx, fsy, fsz):
    f = _impl(law, 2)
    if f is None:
        return None

    def impl(law, p0, p1, p2, p3, delta, fsx, fsy, fsz):
        return f(law, p0, p1, p2, p3, delta, fsx, fsy, fsz)

    return impl


@overload(law_lever_torque, inline="always")
def _ov_lever(law):
    lever = _impl(law, 3)
    if lever is None:
        return None
    # a constant of the law's type: the branch on it is gone once the kernel compiles
    if lever:
        return lambda law: True
    return lambda law: False
