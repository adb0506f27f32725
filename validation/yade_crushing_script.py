"""YADE side of validation/yade_single_crushing.py (run: ``yade -n -j1 -x yade_crushing_script.py in.json out.json``).

The thesis's set-up (Ch. IV §3.2, Table IV.3) in YADE 2023.02a: ``pack.regularHexa`` carved
by ``pack.inSphere``, JCFPM bonds made at the first step with ``interactionDetectionFactor
= γ_int``, two rigid frictionless walls (FrictMat), the top one moving down at constant
speed, NewtonIntegrator(damping), ``dt = safety × PWaveTimeStep()``. Writes the
force–displacement history, the crack counts and the speed to ``out.json``, and the state
the pieces are counted from: ball centres at the start and at the end, the bonded pairs
made at the first step and which of them still hold at the end (cohesive).
"""
import json
import sys
import time

from yade import pack

cfg = json.load(open(sys.argv[-2]))
out_path = sys.argv[-1]
g = cfg["gamma_int"]
v = cfg["loading_rate"]
O.materials.append(JCFpmMat(type=1, young=cfg["young"], poisson=cfg["poisson"], frictionAngle=cfg["friction_angle"],
                            tensileStrength=cfg["tensile_strength"], cohesion=cfg["cohesion"],
                            density=cfg["density"], label="ball"))
O.materials.append(FrictMat(young=cfg["platen_young"], poisson=cfg["platen_poisson"], frictionAngle=0.0,
                            density=cfg["density"], label="platen"))
sp = O.bodies.append(pack.regularHexa(pack.inSphere((0, 0, 0), cfg["carve_diameter"] / 2.0),
                                      radius=cfg["ball_diameter"] / 2.0, gap=0, material="ball"))
r = cfg["ball_diameter"] / 2.0
zs = [O.bodies[i].state.pos[2] for i in sp]
ztop, zbot = max(zs) + r, min(zs) - r
bottom = O.bodies.append(utils.wall((0, 0, zbot), axis=2, material="platen"))
top = O.bodies.append(utils.wall((0, 0, ztop), axis=2, material="platen"))
O.bodies[top].state.vel = Vector3(0, 0, -v)

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=g, label="bo1"), Bo1_Wall_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=g, label="ig2"), Ig2_Wall_Sphere_ScGeom()],
        [Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1), Ip2_FrictMat_FrictMat_FrictPhys()],
        [Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM(label="jcf"), Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=cfg["damping"]),
]
O.dt = cfg["dt_safety"] * PWaveTimeStep()
every = cfg["record_every"]
hist = []


def record():
    f = O.forces.f(top)[2]
    fb = -O.forces.f(bottom)[2]
    # travel at the force evaluation of this step (the wall moved after it)
    disp = max(0.0, ztop - O.bodies[top].state.pos[2] - v * O.dt)
    hist.append((O.iter, O.time, disp, f, fb, jcf.nbTensCracks, jcf.nbShearCracks))


O.engines = O.engines + [PyRunner(command="record()", iterPeriod=every)]
O.step()  # bonding step
n_bonds = sum(1 for i in O.interactions if i.isReal and isinstance(i.phys, JCFpmPhys) and i.phys.isCohesive)
n_inter = sum(1 for i in O.interactions if i.isReal)
bonds = sorted((min(i.id1, i.id2), max(i.id1, i.id2)) for i in O.interactions
               if i.isReal and isinstance(i.phys, JCFpmPhys) and i.phys.isCohesive)
start = [tuple(O.bodies[i].state.pos) for i in sp]
bo1.aabbEnlargeFactor = -1
ig2.interactionDetectionFactor = -1
nsteps = cfg["steps"]
t0 = time.time()
O.run(nsteps - 1, True)
wall = time.time() - t0


def holds(a, b):
    # a broken bond loses isCohesive; once its balls separate YADE erases the interaction
    if not O.interactions.has(a, b):
        return False
    i = O.interactions[a, b]
    return bool(i.isReal and isinstance(i.phys, JCFpmPhys) and i.phys.isCohesive)


res = dict(n_balls=len(sp), n_bonds=n_bonds, n_interactions_step1=n_inter, dt=O.dt, steps=O.iter,
           wall_time=wall, it_per_s=(nsteps - 1) / wall, threads=O.numThreads, history=hist,
           tensile=jcf.nbTensCracks, shear=jcf.nbShearCracks, ball_ids=list(sp), radius=r, start=start,
           end=[tuple(O.bodies[i].state.pos) for i in sp], bonds=bonds, intact_end=[holds(a, b) for a, b in bonds])
json.dump(res, open(out_path, "w"))
print("YADE done", len(sp), n_bonds, O.iter, wall)
