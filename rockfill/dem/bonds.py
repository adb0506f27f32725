"""Bonded pairs (JCFPM) as a persistent list of arrays attached to a scene.

Bonds are made once, from a given pair list (e.g. an agglomerate builder's) or from the
positions by Eq. IV.11, ``D_AB ≤ γ_int (R_A + R_B)``; after that ``γ_int`` plays no role:
new contacts come from contact detection and need a real overlap. A bonded pair is kept
out of the contact-detection list while the bond exists (cohesive, or broken in shear and
still in compression); once the bond is erased the pair is handed back and any later
touch is an ordinary frictional contact of the scene's law, with a fresh shear history.

Usage::

    bonds = attach_bonds(scene, JCFPMLaw(t, c, phi_b, phi_c), pairs=agg.bonds)
    scene.run(1000)
    bonds.breaks_table()          # step, time, mode, x, y, z of every break
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numba
import numpy as np

from rockfill.dem.kernels import bonds as KB
from rockfill.dem.kernels import detect as KD
from rockfill.dem.kernels import forces as KF
from rockfill.dem.laws.jcfpm import COHESIVE, FRICTIONAL, GONE, MODE_NAMES, SHEAR, TENSILE, JCFPMLaw, mix_jcfpm
from rockfill.dem.state import ContactView
from rockfill.errors import InputError

#: empty force sums: a bond kernel given them writes the bonds' rows only (never written, so shared)
_NO_SUMS = np.empty((0, 3))


@dataclass
class BondList:
    """Bonds, one row per bonded pair (structure of arrays).

    Attributes
    ----------
    i, j : ndarray (K,) int64
        Rows of the two balls, ``i < j``.
    state : ndarray (K,) uint8
        ``COHESIVE``, ``FRICTIONAL`` (broken in shear, still in contact) or ``GONE``.
    fresh : ndarray (K,) uint8
        1 until the first force evaluation sets ``init_delta``.
    kn, ks : ndarray (K,)
        Normal and shear stiffness [N/m].
    tan_phi : ndarray (K,)
        Friction coefficient of the pair [-].
    fn_max, fs_max, area : ndarray (K,)
        Tensile limit ``t A`` [N], shear limit at zero normal force ``c A`` [N], ``A_int`` [m²].
    init_delta : ndarray (K,)
        Overlap at bonding [m] (YADE ``initD``); the normal force is ``k_n (δ − init_delta)``.
    delta, fn : ndarray (K,)
        Overlap [m] and normal force (tension negative) [N] of the last step.
    normal, cpoint, fs, force : ndarray (K, 3)
        Unit normal ``i → j``, contact point [m], shear force history [N], total force on ``j`` [N].
    break_step : ndarray (K,) int64
        Steps completed before the step the bond broke in (YADE's ``iter``), -1 if intact.
    break_time : ndarray (K,)
        Time of the break [s] (``nan`` if intact).
    break_mode : ndarray (K,) uint8
        ``TENSILE`` (1), ``SHEAR`` (2), 0 if intact.
    break_pos : ndarray (K, 3)
        Contact point at the break [m].
    """

    i: np.ndarray
    j: np.ndarray
    state: np.ndarray
    fresh: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    tan_phi: np.ndarray
    fn_max: np.ndarray
    fs_max: np.ndarray
    area: np.ndarray
    init_delta: np.ndarray
    delta: np.ndarray
    fn: np.ndarray
    normal: np.ndarray
    cpoint: np.ndarray
    fs: np.ndarray
    force: np.ndarray
    break_step: np.ndarray
    break_time: np.ndarray
    break_mode: np.ndarray
    break_pos: np.ndarray

    @property
    def k(self) -> int:
        return int(self.i.shape[0])

    def arrays(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def intact(self) -> np.ndarray:
        """Bonds still cohesive, shape (K,) bool."""
        return self.state == COHESIVE

    def counts(self) -> dict:
        """Numbers of intact, tensile-broken and shear-broken bonds."""
        return dict(intact=int(np.count_nonzero(self.state == COHESIVE)),
                    tensile=int(np.count_nonzero(self.break_mode == TENSILE)),
                    shear=int(np.count_nonzero(self.break_mode == SHEAR)))

    def broken_per_ball(self, n: int) -> np.ndarray:
        """Broken bonds of each ball, shape (n,) (YADE ``nbBrokenBonds``)."""
        b = self.break_mode > 0
        return (np.bincount(self.i[b], minlength=n) + np.bincount(self.j[b], minlength=n)).astype(np.int64)


def bond_pairs(positions, radii, gamma_int: float = 1.0) -> np.ndarray:
    """Pairs with ``D_AB ≤ γ_int (R_A + R_B)`` (Eq. IV.11), ``(K, 2)``, ``i < j``, sorted.

    The test is YADE's, ``(γ (R_A+R_B))² − D² ≥ 0`` in float64 (see
    :func:`rockfill.breakage.agglomerates.bond_pairs_yade`, which this calls).
    """
    from rockfill.breakage.agglomerates import bond_pairs_yade

    if not (isinstance(gamma_int, (int, float)) and math.isfinite(gamma_int) and gamma_int >= 1.0):
        raise InputError("must be >= 1 (Eq. IV.11)", source="bond_pairs", field="gamma_int", value=gamma_int)
    return bond_pairs_yade(positions, radii, gamma_int)


def make_bonds(scene, law: JCFPMLaw, pairs) -> BondList:
    """Bond list for ``pairs`` (rows of ``scene.particles``) with JCFPM parameters."""
    law = law.validated()
    p = scene.particles
    pr = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    if pr.size and (pr.min() < 0 or pr.max() >= p.n):
        raise InputError("bond refers to a missing sphere", source="make_bonds", field="pairs",
                         value=int(pr.max() if pr.max() >= p.n else pr.min()), allowed=f"0..{p.n - 1}")
    if np.any(pr[:, 0] == pr[:, 1]):
        raise InputError("a bond needs two different spheres", source="make_bonds", field="pairs")
    pr = np.sort(pr, axis=1)
    pr = np.unique(pr, axis=0)  # sorted by (i, j), duplicates dropped
    i, j = np.ascontiguousarray(pr[:, 0]), np.ascontiguousarray(pr[:, 1])
    k = i.shape[0]
    mats = scene._mats
    mi, mj = p.material[i], p.material[j]
    prm = mix_jcfpm(law, mats[mi, 0], mats[mi, 1], p.radius[i], mats[mj, 0], mats[mj, 1], p.radius[j])
    z = np.zeros(k)
    z3 = np.zeros((k, 3))
    return BondList(i, j, np.full(k, COHESIVE, np.uint8), np.ones(k, np.uint8), prm["kn"], prm["ks"],
                    prm["tan_phi"], prm["fn_max"], prm["fs_max"], prm["area"], z.copy(), z.copy(), z.copy(),
                    z3.copy(), z3.copy(), z3.copy(), z3.copy(), np.full(k, -1, np.int64), np.full(k, np.nan),
                    np.zeros(k, np.uint8), np.full((k, 3), np.nan))


class Bonds:
    """The bond family of one scene: the list, its law, and the per-step kernel.

    Created by :func:`attach_bonds`; available as ``scene.bonds``.
    """

    def __init__(self, scene, law: JCFPMLaw, blist: BondList):
        self.law = law
        self.list = blist
        self._n = scene.particles.n
        self._order = None  # (scene slab labels it was made for, order, starts)
        self._excluded = None
        self._update_excluded()

    # -- contact detection: bonded pairs are not contacts
    def _update_excluded(self):
        b = self.list
        live = b.state != GONE
        self._excluded = np.ascontiguousarray(b.i[live] * self._n + b.j[live])

    def keep_pairs(self, scene, i, j):
        """Mask of candidate pairs that are not live bonds (the scene's pair filter)."""
        if self._excluded.shape[0] == 0 or i.shape[0] == 0:
            return np.ones(i.shape[0], bool)
        return KD.match_keys(self._excluded, i * self._n + j) < 0

    def permute(self, old_to_new: np.ndarray) -> np.ndarray:
        """Rename the balls after the scene reordered its rows (:meth:`Scene.sort_spatially`).

        ``old_to_new[r]`` is the new row of old row ``r``. Bonds whose ``i`` and ``j``
        swap flip their vectors that point from ``i`` to ``j`` or act on ``j`` (normal,
        shear force, force); the rows are then sorted by the new ``(i, j)``, so that the
        bond loop walks the balls in their new order. Returns the bond order used
        (new bond ``k`` is old bond ``order[k]``).
        """
        b = self.list
        i = old_to_new[b.i]
        j = old_to_new[b.j]
        swapped = i > j
        a = np.minimum(i, j)
        c = np.maximum(i, j)
        for name in ("normal", "fs", "force"):
            v = getattr(b, name)
            v[swapped] *= -1.0
        order = np.argsort(a * self._n + c, kind="stable")
        b.i = a
        b.j = c
        for f in fields(b):
            setattr(b, f.name, np.ascontiguousarray(getattr(b, f.name)[order]))
        self._order = None
        self._update_excluded()
        return order

    def remove_balls(self, old_to_new: np.ndarray) -> np.ndarray:
        """Drop the bonds of removed balls and rename the others (:meth:`Scene.remove_spheres`).

        ``old_to_new[r]`` is the new row of old row ``r``, ``-1`` for a removed ball (one
        entry per ball at bonding). A bond with a removed ball is dropped, whatever its
        state (its break record goes with it: :meth:`breaks_table` then lists the
        breaks of surviving bonds only); the others are renamed and sorted as by
        :meth:`permute`, with their state, history and last forces unchanged. Returns
        the old bond index of every kept bond (new bond ``k`` is old bond ``kept[k]``).
        """
        o2n = np.asarray(old_to_new)
        if o2n.ndim != 1 or not np.issubdtype(o2n.dtype, np.integer) or o2n.shape[0] != self._n:
            # rows added after bonding: the bonds cannot tell which rows are new
            raise InputError("needs one integer entry per ball bonded (were spheres added after bonding?)",
                             source="Bonds.remove_balls", field="old_to_new", value=f"{o2n.dtype}{o2n.shape}",
                             allowed=f"({self._n},) int")
        o2n = o2n.astype(np.int64)
        n_new = int(np.count_nonzero(o2n >= 0))
        alive = o2n[o2n >= 0]
        if alive.size and (alive.max() >= n_new or np.unique(alive).size != n_new):
            raise InputError("kept balls must be renamed to 0..n_kept-1, each once", source="Bonds.remove_balls",
                             field="old_to_new", value=int(alive.max()), allowed=f"0..{n_new - 1}")
        b = self.list
        kept = np.flatnonzero((o2n[b.i] >= 0) & (o2n[b.j] >= 0))
        for f in fields(b):
            setattr(b, f.name, np.ascontiguousarray(getattr(b, f.name)[kept]))
        self._n = n_new  # the key base of _excluded and of permute's sort
        order = self.permute(o2n)  # also resets _order and _excluded
        return kept[order]

    def view(self) -> ContactView:
        """The bonds that carry force now, as a :class:`~rockfill.dem.state.ContactView`.

        Bonds not ``GONE`` and evaluated at least once (a fresh bond has no contact point
        and no force yet). Same conventions as ``scene.contacts``: ``i < j`` rows of the
        balls, ``normal`` from ``i`` to ``j``, ``fn`` compression positive (**negative
        for a bond in tension**), ``normal_force = fn * normal`` and ``shear_force`` act on
        ``j``, ``delta`` is the geometric overlap (the bond force follows ``δ − δ_0``, not
        ``δ``). A ``FRICTIONAL`` bond (broken in shear, Eq. IV.15) is included even without
        geometric overlap: the law keeps it, with ``F_n = k_n (δ − δ_0) ≥ 0``, until
        ``δ < δ_0``, and the engine applies its force to both balls.
        """
        b = self.list
        k = np.flatnonzero((b.state != GONE) & (b.fresh == 0))
        fn_vec = b.fn[k, None] * b.normal[k]
        return ContactView(b.i[k], b.j[k], b.cpoint[k], b.normal[k], b.delta[k], b.fn[k], fn_vec,
                           b.force[k] - fn_vec)

    # -- per step
    def _sum_order(self, scene):
        """The bonds' order of summation, on the scene's slabs (remade when the scene remade them)."""
        label = scene._slab_label
        if self._order is None or self._order[0] is not label:
            b = self.list
            self._order = (label, *KF.slab_order(label, b.i, b.j, scene.slabs))
        return self._order[1], self._order[2]

    def _check_balls(self, scene):
        n = scene.particles.n
        if n != self._n:
            # removals go through Scene.remove_spheres -> remove_balls; added rows have no bonds,
            # and the pair keys (i * n + j) of the excluded list would be wrong
            what = "added after bonding" if n > self._n else "removed without Scene.remove_spheres"
            raise InputError(f"spheres were {what}", source="Bonds", field="spheres", value=n,
                             allowed=f"the {self._n} bonded (add all spheres before attach_bonds)")

    def _rows(self):
        b = self.list
        return (b.i, b.j, b.state, b.fresh, b.kn, b.ks, b.tan_phi, b.fn_max, b.fs_max, b.init_delta, b.normal, b.fs,
                b.fn, b.force, b.cpoint, b.delta, b.break_step, b.break_mode, b.break_pos, b.break_time)

    def __call__(self, scene):
        p = scene.particles
        self._check_balls(scene)
        args = (self.law, p.pos, p.vel, p.angvel, p.radius, *self._rows(), scene.step_count, scene.time, scene.dt)
        order, starts = self._sum_order(scene)
        if numba.get_num_threads() == 1:
            gone = KB.bond_forces_scatter(*args, order, p.force, p.torque)
        else:
            # joining bonds on this thread, then one launch for the slabs: the same sums in
            # the same order as the serial kernel
            gone = KB.bond_forces_scatter(*args, order[:starts[1]], p.force, p.torque)
            gone += KB.bond_forces_slabs(*args, order, starts, p.force, p.torque)
        self.erased(scene, gone)

    def erased(self, scene, gone):
        """``gone`` bonds were erased: they go back to contact detection at the next step."""
        if gone:
            # erased pairs go back to contact detection at the next step
            self._update_excluded()
            scene._need_rebuild = True

    def slab_step_start(self, scene):
        """The bonds' part of the scene's one-launch step (:func:`~rockfill.dem.kernels.step.slab_steps`).

        Computes the bonds that join two slabs (their rows only). Returns what the kernel
        takes as ``bond_law, bonds, bond_clock``, and the number of joining bonds erased;
        hand ``bonds`` and that number to :meth:`slab_step_end` after the kernel.
        """
        p = scene.particles
        law, bonds = self.burst_args(scene)
        order, starts, rows = bonds[1], bonds[2], bonds[4:]
        # empty force arrays: the bonds' rows only, no sums onto the balls
        gone = KB.bond_forces_scatter(law, p.pos, p.vel, p.angvel, p.radius, *rows, scene.step_count,
                                      scene.time, scene.dt, order[:starts[1]], _NO_SUMS, _NO_SUMS)
        return law, bonds, (scene.step_count, scene.time), int(gone)

    def burst_args(self, scene):
        """``(bond_law, bonds)`` for the step kernels: ``bonds = (slab labels, order, starts, per-slab erase counters, *rows)``.

        ``order`` lists the bonds that join two slabs, then each slab's (``starts``); the
        one-thread burst takes all of it. The burst kernels compute the joining bonds
        themselves, :meth:`slab_step_start` before its launch. Hand the number erased back
        to :meth:`erased`.
        """
        self._check_balls(scene)
        order, starts = self._sum_order(scene)
        return self.law, (scene._slab_label, order, starts, np.zeros(starts.shape[0] - 2, np.int64), *self._rows())

    def slab_step_end(self, scene, bonds, joining_gone):
        """After the one-launch step: hand the bonds erased in it back to contact detection."""
        self.erased(scene, joining_gone + int(bonds[3].sum()))

    # -- results
    def counts(self) -> dict:
        return self.list.counts()

    def energy(self) -> float:
        """Elastic energy stored in the live bonds ``½(F_n²/k_n + |F_s|²/k_s)`` [J]."""
        b = self.list
        live = b.state != GONE
        e = 0.5 * b.fn[live] ** 2 / b.kn[live]
        ks = b.ks[live]
        fs2 = (b.fs[live] ** 2).sum(1)
        e = e + np.where(ks > 0, 0.5 * fs2 / np.where(ks > 0, ks, 1.0), 0.0)
        return float(e.sum())

    def breaks_table(self):
        """Every break as a DataFrame ``step, time, mode, x, y, z, bond, i, j``, in time order."""
        import pandas as pd

        b = self.list
        k = np.flatnonzero(b.break_mode > 0)
        k = k[np.lexsort((k, b.break_step[k]))]
        return pd.DataFrame({
            "step": b.break_step[k], "time": b.break_time[k],
            "mode": [MODE_NAMES[int(m)] for m in b.break_mode[k]],
            "x": b.break_pos[k, 0], "y": b.break_pos[k, 1], "z": b.break_pos[k, 2],
            "bond": k, "i": b.i[k], "j": b.j[k],
        })


def attach_bonds(scene, law: JCFPMLaw, *, pairs=None, gamma_int: float = 1.0, blist: BondList | None = None) -> Bonds:
    """Bond spheres of ``scene`` with the JCFPM and run the bonds every step.

    Parameters
    ----------
    scene : Scene
        Spheres must all be added already.
    law : JCFPMLaw
        Bond strengths and post-failure rules.
    pairs : array_like (K, 2), optional
        Bonded rows; default: Eq. IV.11 on the current positions with ``gamma_int``.
    gamma_int : float
        Interaction range coefficient, only used when ``pairs`` is not given.
    blist : BondList, optional
        A stored list (checkpoint resume) instead of new bonds.

    Returns
    -------
    Bonds
        Also stored as ``scene.bonds``.

    Notes
    -----
    B5, Eqs. IV.11–IV.15. The stiffnesses use the spheres' materials (Young's modulus and
    Poisson's ratio as ``k_s/k_n``, YADE's convention); strengths and friction angles come
    from ``law``.
    """
    if getattr(scene, "bonds", None) is not None:
        raise InputError("the scene already has bonds", source="attach_bonds")
    if scene.particles.n == 0:
        raise InputError("no spheres to bond", source="attach_bonds")
    if blist is None:
        if pairs is None:
            pairs = bond_pairs(scene.particles.pos, scene.particles.radius, gamma_int)
        blist = make_bonds(scene, law, pairs)
    bonds = Bonds(scene, law, blist)
    scene.bonds = bonds
    scene.add_force_kernel(bonds)
    scene.pair_filters.append(bonds.keep_pairs)
    scene._need_rebuild = True
    return bonds


__all__ = ["BondList", "Bonds", "COHESIVE", "FRICTIONAL", "GONE", "SHEAR", "TENSILE", "attach_bonds",
           "bond_pairs", "make_bonds"]
