"""The discrete element engine: spheres, walls, contacts, integration (no rockfill words).

Public API::

    from rockfill.dem import Scene, Material, LinearLaw, HertzMindlinLaw, hertz_mindlin
    from rockfill.dem import plane, disc, cylinder, Servo, DeadLoad, Vibration
    from rockfill.dem import save_checkpoint, load_checkpoint
    from rockfill.dem import JCFPMLaw, attach_bonds          # bonded particles (Eqs. IV.11-IV.15)
    from rockfill.dem import FlexibleMembrane                # a confining pressure on a sample's outer spheres

Arrays for measurements and output: ``scene.particles`` (pos, vel, angvel, radius, mass,
...), ``scene.contacts`` / ``scene.wall_contacts`` (:class:`ContactView`: i, j, cpoint,
normal, delta, fn, normal_force, shear_force), ``scene.wall_forces``, ``scene.energy()``.
"""

from rockfill.dem.bonds import attach_bonds
from rockfill.dem.io.checkpoint import load_checkpoint, save_checkpoint
from rockfill.dem.laws.jcfpm import JCFPMLaw
from rockfill.dem.laws import HertzMindlinLaw, LinearLaw, hertz_mindlin, register_law
from rockfill.dem.materials import Material
from rockfill.dem.membrane import FlexibleMembrane
from rockfill.dem.recorders import EnergyRecorder, Recorder, WallForceRecorder
from rockfill.dem.scene import Scene
from rockfill.dem.state import FIX_ALL, FIX_TRANSLATION, ContactList, ContactView, Particles
from rockfill.dem.timestep import p_wave_timestep
from rockfill.dem.walls import DeadLoad, Servo, Vibration, Wall, cylinder, disc, plane

__all__ = [
    "FIX_ALL", "FIX_TRANSLATION", "ContactList", "ContactView", "EnergyRecorder", "FlexibleMembrane",
    "HertzMindlinLaw", "JCFPMLaw",
    "LinearLaw", "attach_bonds", "DeadLoad", "Material", "Particles", "Recorder", "Scene", "Servo", "Vibration",
    "Wall", "WallForceRecorder", "cylinder", "disc",
    "hertz_mindlin", "load_checkpoint", "p_wave_timestep", "plane", "register_law", "save_checkpoint",
]
