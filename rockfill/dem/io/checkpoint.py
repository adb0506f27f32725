"""Checkpoint a scene to one ``.npz`` file and resume it bit for bit.

Everything the next step reads is stored: sphere arrays (half-step velocities included),
both contact lists with their history, the Verlet reference positions, the detector's
cell size and counters, wall positions/velocities, step, time, dt and the number of slabs
of the force sum. The contact order of the force sum is rebuilt from the stored lists and
reference positions, deterministically. Recorders and extra force kernels are
Python callables and are not stored; add them again after loading.
The file is written to a temporary name and moved into place with :func:`os.replace`,
so a crash never leaves a half-written checkpoint.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rockfill.atomic import atomic_savez
from rockfill.errors import InputError
from rockfill.dem.detection.grid import GridDetector
from rockfill.dem.laws.base import registered_laws
from rockfill.dem.materials import Material
from rockfill.dem.state import ContactList, Particles
from rockfill.dem.walls import DRIVE_VIB, DeadLoad, Servo, Vibration, Wall, WallArrays

#: 2: walls may carry a dead load and a vibration (their state in ``wa_drive``)
_VERSION = 2


def _meta(scene) -> dict:
    walls = []
    for w in scene.walls:
        walls.append(dict(kind=w.kind, point=w.point.tolist(), axis=w.axis.tolist(), radius=w.radius,
                          length=w.length, material=w.material, velocity=list(map(float, w.velocity)),
                          name=w.name, servo=None if w.servo is None else dict(
                              target_stress=w.servo.target_stress, area=w.servo.area,
                              max_speed=w.servo.max_speed, gain=w.servo.gain),
                          load=None if w.load is None else dict(force=w.load.force, mass=w.load.mass,
                                                                damping=w.load.damping),
                          vibration=None if w.vibration is None else dict(
                              amplitude=w.vibration.amplitude, angular_frequency=w.vibration.angular_frequency,
                              phase=w.vibration.phase, start=w.vibration.start)))
    return dict(
        version=_VERSION,
        materials=[dict(young=m.young, poisson=m.poisson, density=m.density, friction_angle=m.friction_angle,
                        name=m.name) for m in scene.materials],
        law=dict(name=type(scene.law).__name__, fields=scene.law._asdict()),
        walls=walls,
        scene=dict(gravity=scene.gravity.tolist(), damping=scene.damping, dt_fixed=scene._dt_fixed,
                   dt=scene._dt, dt_safety=scene.dt_safety, skin=scene._skin, skin_factor=scene.skin_factor,
                   check_timestep=scene.check_timestep, runaway_factor=scene.runaway_factor,
                   check_every=scene.check_every, track_orientation=scene.track_orientation, slabs=scene.slabs,
                   step=scene.step_count, time=scene.time,
                   next_id=scene._next_id, need_rebuild=scene._need_rebuild, energy_scale=scene._energy_scale,
                   detector=None if scene.detector is None else scene.detector.state()),
    )


def save_checkpoint(scene, path) -> Path:
    """Write ``scene`` to ``path`` (``.npz``) atomically; returns the path."""
    path = Path(path)
    arrays = {}
    for k, v in scene.particles.arrays().items():
        arrays["p_" + k] = v
    for k, v in scene.pairs.arrays().items():
        arrays["c_" + k] = v
    for k, v in scene.wall_pairs.arrays().items():
        arrays["w_" + k] = v
    wa = scene.wall_arrays
    for k in ("point", "velocity", "ref_point", "force", "drive", "radius"):
        arrays["wa_" + k] = getattr(wa, k)
    arrays["ref_pos"] = scene._ref_pos
    arrays["integ"] = scene._integ
    arrays["wall_k"] = scene._wall_k
    meta = _meta(scene)
    if getattr(scene, "bonds", None) is not None:
        # bonds are state, not a callable: stored and re-attached on load
        for k, v in scene.bonds.list.arrays().items():
            arrays["b_" + k] = v
        meta["bonds"] = dict(law=scene.bonds.law._asdict())
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    atomic_savez(path, **arrays)
    return path


def _law_from(meta):
    by_name = {c.__name__: c for c in registered_laws()}
    cls = by_name.get(meta["name"])
    if cls is None:
        raise InputError("unknown contact law", field="law", value=meta["name"], allowed=", ".join(by_name))
    return cls(**meta["fields"])


def load_checkpoint(path):
    """Rebuild a :class:`~rockfill.dem.scene.Scene` from a checkpoint written by :func:`save_checkpoint`."""
    from rockfill.dem.scene import Scene

    try:
        data = np.load(Path(path), allow_pickle=False)
        meta = json.loads(bytes(data["meta"]).decode())
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"not a readable checkpoint ({exc.__class__.__name__})", source=str(path)) from None
    if int(meta.get("version", 1)) > _VERSION:
        raise InputError("checkpoint written by a newer rockfill", source=str(path), field="version",
                         value=meta.get("version"), allowed=f"<= {_VERSION}")
    s = meta["scene"]
    scene = Scene([Material(**m) for m in meta["materials"]], _law_from(meta["law"]), gravity=s["gravity"],
                  damping=s["damping"], dt=s["dt_fixed"], dt_safety=s["dt_safety"], skin=s["skin"],
                  skin_factor=s["skin_factor"], check_timestep=s["check_timestep"],
                  runaway_factor=s["runaway_factor"], check_every=s["check_every"],
                  track_orientation=s["track_orientation"],
                  # written before slabs existed: forces were summed in contact order, i.e. one slab
                  slabs=s.get("slabs", 1))
    for w in meta["walls"]:
        servo = None if w["servo"] is None else Servo(**w["servo"])
        load = None if w.get("load") is None else DeadLoad(**w["load"])
        vibration = None if w.get("vibration") is None else Vibration(**w["vibration"])
        scene.walls.append(Wall(w["kind"], np.array(w["point"]), np.array(w["axis"]), w["radius"], w["length"],
                                w["material"], np.array(w["velocity"]), servo, w["name"], load, vibration))
    restore_state(scene, data, meta)
    if meta.get("bonds") is not None:
        from rockfill.dem.bonds import BondList, attach_bonds
        from rockfill.dem.laws.jcfpm import JCFPMLaw

        blist = BondList(**{k: np.array(data["b_" + k]) for k in BondList.__dataclass_fields__})
        need = scene._need_rebuild
        attach_bonds(scene, JCFPMLaw(**meta["bonds"]["law"]), blist=blist)
        scene._need_rebuild = need  # the stored contact list already excludes the bonded pairs
    return scene


def restore_state(scene, data, meta) -> None:
    s = meta["scene"]
    names = Particles.__dataclass_fields__
    scene.particles = Particles(**{k: np.array(data["p_" + k]) for k in names})
    scene.pairs = ContactList(**{k: np.array(data["c_" + k]) for k in ContactList.__dataclass_fields__})
    scene.wall_pairs = ContactList(**{k: np.array(data["w_" + k]) for k in ContactList.__dataclass_fields__})
    scene.wall_arrays = WallArrays.of(scene.walls)
    # the drive's state (a loaded wall's speed, the vibration's step speed): not in older files
    for k in ("point", "velocity", "ref_point", "force") + (("radius",) if "wa_radius" in data else ()):
        getattr(scene.wall_arrays, k)[:] = data["wa_" + k]
    if "wa_drive" in data:
        # older files have fewer columns (no servo cylinder): the rest keep WallArrays.of's
        d = np.asarray(data["wa_drive"])
        scene.wall_arrays.drive[:, :d.shape[1]] = d
    for k, w in enumerate(scene.walls):
        w.point = scene.wall_arrays.point[k].copy()
        # a dead-load wall's speed is the drive's state; the others' without their vibration
        w.velocity = np.zeros(3) if w.load is not None else (
            scene.wall_arrays.velocity[k] - scene.wall_arrays.drive[k, DRIVE_VIB] * scene.wall_arrays.axis[k])
    scene._ref_pos = np.array(data["ref_pos"])
    scene._integ = np.array(data["integ"])
    scene._wall_k = np.array(data["wall_k"])
    scene._dt = s["dt"]
    scene.step_count = int(s["step"])
    scene.time = float(s["time"])
    scene._next_id = int(s["next_id"])
    scene._need_rebuild = bool(s["need_rebuild"])
    scene._energy_scale = float(s["energy_scale"])
    scene.detector = None if s["detector"] is None else GridDetector.from_state(s["detector"])
    scene._make_sum_order()
