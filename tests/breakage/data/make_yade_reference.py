"""Regenerate yade_agglomerates.npz with YADE (run: ``yade -n -x make_yade_reference.py``).

Builds the agglomerates of thesis Ch. IV §3 with ``pack.regularHexa`` carved by
``pack.inSphere`` and bonds them with JCFPM at the first step, as the thesis did, and
saves the ball centres and the cohesive pairs. Generated with YADE 2023.02a (Debian,
yade-double).
"""
import numpy as np
from yade import pack

CASES = {  # name: (inSphere radius [m], ball radius [m], gamma_int)
    "d7.76_de0.36": (3.88e-3, 0.18e-3, 1.0),
    "d7.76_de0.75": (3.88e-3, 0.375e-3, 1.0),
    "d7.50_de0.36": (3.75e-3, 0.18e-3, 1.0),
    # the size_flaws study's 8.625 and 9.75 mm particles (carved at 7.76 mm x d / 7.5 mm):
    # their coordinates tell YADE's order of summing |n|^2 from others
    "d8.924_de0.36": (4.462e-3, 0.18e-3, 1.0),
    "d10.088_de0.36": (5.044e-3, 0.18e-3, 1.0),
}
out = {}
for name, (R, r, g) in CASES.items():
    O.reset()
    O.materials.append(JCFpmMat(type=1, young=6e9, poisson=0.3, frictionAngle=0.5,
                                tensileStrength=20.6e6, cohesion=206e6, density=2650))
    O.bodies.append(pack.regularHexa(pack.inSphere((0, 0, 0), R), radius=r, gap=0))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=g)]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=g)],
                        [Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1)],
                        [Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM()]),
        NewtonIntegrator(damping=0.8),
    ]
    O.dt = 1e-9
    O.step()
    pairs = np.array(sorted((min(i.id1, i.id2), max(i.id1, i.id2)) for i in O.interactions
                            if i.isReal and i.phys.isCohesive), dtype=np.uint16).reshape(-1, 2)
    out[name + "_positions"] = np.array([b.state.pos for b in O.bodies])
    out[name + "_bonds"] = pairs
    print(name, len(O.bodies), len(pairs))
np.savez_compressed("yade_agglomerates.npz", **out)
