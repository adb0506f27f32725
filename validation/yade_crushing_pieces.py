"""How the YADE-compatible Table IV.3 particles break: pieces and crack planes (issue 4, C2).

    python validation/yade_crushing_pieces.py                       # d_e = 0.36, 0.5, 0.75 mm
    python validation/yade_crushing_pieces.py --ball-diameter 0.75e-3 --end-strain 0.05

Thesis Ch. IV §3.3 (Fig. IV.13/IV.14, particle No. 1 = the 6433-ball agglomerate): "the
agglomerate splits into two main pieces"; Ch. V §2: "2 or 3 main pieces". Each particle
(builder "yade", Table IV.3, the shipped ``single_crushing.toml`` with ``ball_diameter``
changed) runs to 3 % strain with a checkpoint and VTK frames, then is resumed to
``--end-strain`` (a continuation: only ``run.max_strain`` differs). At the peak, at 3 % and
at the end it reports: broken bonds, intact-bond components, crack pieces
(:func:`~rockfill.breakage.fragments.find_crack_pieces`, at crack openings 0 and 0.05 d_e),
main pieces (>= 10 % of the ball volume) by both, the opening of the broken bonds, and the
orientation of the crack planes to the loading axis (``axis_angle`` 0° = a vertical plane:
a Brazilian-like split), one plane of all broken bonds and one per interface of two main
crack pieces. The peak state is read from the VTK frame nearest the peak (``--vtk-every``).
Writes ``<out>/de<d_e>/`` (run files, frames; the last frame, balls coloured by
``crack_piece``, is ``vtk/crush_particles_<last>.vtu``) and ``<out>/pieces.json``.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parent / "rockfill" / "data" / "configs" / "single_crushing.toml"


def _plane(cp):
    return dict(pieces=list(cp.pieces), bonds=cp.n_bonds, axis_angle_deg=round(cp.axis_angle, 1),
                axis_offset_mm=round(cp.axis_offset * 1e3, 3), thickness_mm=round(cp.thickness * 1e3, 3),
                normal=[round(float(x), 3) for x in cp.normal])


def describe_state(pos, radii, pairs, intact, break_pos, center, d_e) -> dict:
    """Pieces, openings and crack planes of one state of a crushed agglomerate."""
    from rockfill.breakage.fragments import find_crack_pieces, find_fragments, fit_crack_planes

    fb = find_fragments(radii, pairs, intact)
    out = dict(broken=int((~intact).sum()), bond_components=fb.n_fragments, bond_main=int(fb.main_pieces().size),
               bond_largest=[round(float(x), 3) for x in fb.volume_fractions[:3]])
    sep = np.linalg.norm(pos[pairs[:, 1]] - pos[pairs[:, 0]], axis=1) - radii[pairs[:, 0]] - radii[pairs[:, 1]]
    s = sep[~intact] / d_e
    if s.size:
        out["opening_over_de_q50_q90"] = [round(float(np.quantile(s, q)), 3) for q in (0.5, 0.9)]
        out["open_share"] = round(float((s > 0).mean()), 3)
    for g in (0.0, 0.05):
        fc = find_crack_pieces(pos, radii, pairs, intact, gap=g * d_e)
        out[f"crack_main_gap{g:g}de"] = int(fc.main_pieces().size)
        out[f"crack_largest_gap{g:g}de"] = [round(float(x), 3) for x in fc.volume_fractions[:3]]
        if g == 0.0:
            labels, main = fc.labels, fc.main_pieces()
    allp = fit_crack_planes(pos, pairs, intact, center=center, bond_points=break_pos)
    out["plane_all_broken"] = _plane(allp[0]) if allp else None
    out["planes_between_main_crack_pieces"] = [_plane(cp) for cp in fit_crack_planes(
        pos, pairs, intact, labels, pieces=main, center=center, bond_points=break_pos)]
    return out


def _frames(vtk_dir: Path):
    txt = (vtk_dir / "crush.pvd").read_text()
    return [(float(t), vtk_dir / f) for t, f in re.findall(r'timestep="([^"]+)" group="" part="0" file="([^"]+)"', txt)]


def run_particle(d_e: float, end_strain: float, out: Path, vtk_every: int, progress: bool) -> dict:
    import meshio

    from rockfill.config import load_config, with_overrides
    from rockfill.dem import load_checkpoint
    from rockfill.experiments.single_crushing import CrushingConfig, SingleParticleCrushingTest

    cfg = with_overrides(load_config(CrushingConfig, CONFIG), {"agglomerate.ball_diameter": d_e})
    out.mkdir(parents=True, exist_ok=True)
    ck = out / "checkpoint.npz"
    report = {"ball_diameter": d_e}
    states = {}
    for strain in (cfg.run.max_strain, end_strain):
        c = with_overrides(cfg, {"run.max_strain": strain})
        res = SingleParticleCrushingTest(c).run(progress=progress, checkpoint=ck, vtk_dir=out / "vtk",
                                                vtk_every=vtk_every)
        scene = load_checkpoint(ck)
        b = scene.bonds.list
        pairs = np.stack([b.i, b.j], 1).astype(np.int64)
        radii = np.asarray(scene.particles.radius)
        d = 2.0 * float(radii.mean())
        center = np.asarray(SingleParticleCrushingTest(c).build_agglomerate().center)
        if not states:
            report.update(n_balls=res.n_balls, n_bonds=res.n_bonds, n_touching=res.n_touching,
                          bonded_share=round(res.bonded_share, 4), peak_force=res.peak_force,
                          strength=res.strength, displacement_at_peak=res.displacement_at_peak, rule=res.rule,
                          broken_at_peak=list(res.broken_at_peak))
            # the peak state from the nearest frame; bonds broken by then from the break steps
            h = res.history
            peak_step = int(h["step"].iloc[int(np.argmin(np.abs(h["displacement"] - res.displacement_at_peak)))])
            t, f = min(_frames(out / "vtk"), key=lambda x: abs(x[0] / scene.dt - peak_step))
            step = int(round(t / scene.dt))
            intact = ~((b.break_mode > 0) & (b.break_step <= step))
            states[f"peak (step {step})"] = describe_state(np.asarray(meshio.read(f).points, float), radii, pairs,
                                                           intact, b.break_pos, center, d)
            shutil.copy(ck, out / "checkpoint_3pct.npz")
            shutil.copy(ck.with_name(ck.name + ".history.npz"), out / "checkpoint_3pct.npz.history.npz")
        states[f"{strain:.0%} strain (step {scene.step_count})"] = describe_state(
            np.asarray(scene.particles.pos), radii, pairs, np.asarray(b.intact, bool), b.break_pos, center, d)
        report[f"broken_end_{strain:g}"] = [int((res.breaks["mode"] == m).sum()) for m in ("tensile", "shear")]
        report[f"wall_time_{strain:g}"] = res.wall_time
    report["states"] = states
    report["last_frame"] = str(_frames(out / "vtk")[-1][1])
    return report


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ball-diameter", type=float, action="append", help="d_e [m] (repeatable)")
    ap.add_argument("--end-strain", type=float, default=0.05, help="strain of the continuation (>= 0.03)")
    ap.add_argument("--vtk-every", type=int, default=2500, help="steps between VTK frames")
    ap.add_argument("--out", type=Path, default=HERE / "out" / "crushing_pieces")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    des = a.ball_diameter or [0.75e-3, 0.5e-3, 0.36e-3]
    rep = [run_particle(d, a.end_strain, a.out / f"de{d * 1e3:g}mm", a.vtk_every, not a.quiet) for d in des]
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "pieces.json").write_text(json.dumps(rep, indent=1))
    print(json.dumps(rep, indent=1))


if __name__ == "__main__":
    main()
