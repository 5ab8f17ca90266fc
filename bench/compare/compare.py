#!/usr/bin/python3
"""hopperdem against LAMMPS and LIGGGHTS: the same problem at equal physics, in one invocation.

The problem: the discharge of a 3D flat-bottomed cylindrical hopper (D = 14, B = 9 by default;
--scale multiplies D, the height and the particle count), starting from one settled packing
that hopperdem makes once (fill.method = file for hopperdem, read_data for LAMMPS and
LIGGGHTS), discharged for --steps steps. The contact is the same in the three codes: Hooke
normal force k_n = 500 with a linear tangential spring k_t = 2/7 k_n, Coulomb-capped with the
history reset on sliding (hopperdem contact.tangential = "linear"; LAMMPS gran/hooke/history;
LIGGGHTS hooke/stiffness tangential history), dashpots per unit mass gamma_n = 34.1 (damping
ratio 0.5 for the mean pair), gamma_t = gamma_n/2, mu = 0.6, mu_w = 0.3, dt = 0.001, walls as
sphere-plane contacts, contact points at the radius, no clamp on attraction.

hopperdem also runs SPEC's own model (the paper's CI law n = 36 with Mindlin friction and
mirror walls) from the same packing, as its own rows; --baseline BINARY runs those rows with
another hopperdem binary too (the commit before a change), for the ratio in one invocation.
hopperdem's rows run in both precisions (simulation.precision = "double" and "mixed"; LAMMPS
and LIGGGHTS in double), and each row is set against hopperdem in each.

Printed: particle-steps per second of each code with 1 and 2 threads/ranks, their ratios and
the discharge rates side by side; --json writes the records.

    /usr/bin/python3 bench/compare/compare.py [--steps N] [--scale S] [--repeat R] [--baseline BIN] [--json FILE]

Installs LAMMPS and LIGGGHTS from Debian (apt-get) if they are missing.
"""
import argparse
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HOPPERDEM = ROOT / "build" / "hopperdem"
K_N, MU, MU_W, DT = 500.0, 0.6, 0.3, 0.001
GAMMA_N = 2 * 0.5 * math.sqrt(K_N / 0.43)  # per unit mass: damping ratio 0.5 for the mean pair (m_eff = 0.43)
GAMMA_T = GAMMA_N / 2  # LAMMPS's NULL
DENSITY = 6.0 / math.pi  # a sphere of diameter 1 has mass 1 (SPEC section 1)

# hopperdem's settings for the contact the three codes share, and for SPEC's own model.
EQUAL_PHYSICS = ["contact.law=hooke", f"contact.hooke.stiffness={K_N}", "contact.tangential=linear",
                 "contact.wall_model=plane", "contact.lever_arm=radius", "contact.no_attraction=false",
                 "contact.damping_model=mass_proportional", "contact.damping_limit=false",
                 f"contact.normal_damping={GAMMA_N}", f"contact.tangential_damping={GAMMA_T}",
                 f"contact.wall_normal_damping={GAMMA_N}", f"contact.wall_tangential_damping={GAMMA_T}",
                 f"contact.friction={MU}", f"contact.wall_friction={MU_W}"]
# examples/paper-3d-ff.toml as it is (CI n = 36, Mindlin, mirror walls) at the time step its check
# allows for particles from a file (it assumes they may fall from the top of the hopper, so a
# taller hopper needs a shorter step).
SPEC_MODEL, SPEC_STEP = [], 0.00075


def ensure_installed(packages=(("lammps", "lmp"), ("liggghts", "liggghts"))):
    """Installs from Debian each (package, executable) whose executable is missing."""
    missing = [p for p, exe in packages if not shutil.which(exe)]
    if missing:
        sudo = [] if os.geteuid() == 0 else ["sudo"]
        subprocess.run(sudo + ["apt-get", "update", "-qq"], check=True)
        subprocess.run(sudo + ["apt-get", "install", "-y", "-qq"] + missing, check=True,
                       env=dict(os.environ, DEBIAN_FRONTEND="noninteractive"))


def geometry(scale):
    return {"diameter": 14.0 * scale, "orifice": 9.0, "count": int(round(8000 * scale ** 3)),
            "height": 50.0 * scale}


def settle(work, geo):
    """A settled packing made by hopperdem with the shared contact (filled gradually, gate closed)."""
    out = work / "settle"
    packing = work / "packing.csv"
    if packing.exists():
        return packing
    rate = 200.0 * (geo["diameter"] / 14.0) ** 2  # the feed scales with the cross-section
    fill_time = geo["count"] / rate + 5
    command = [str(HOPPERDEM), "run", str(ROOT / "examples" / "paper-3d-ff.toml"), "--out", str(out),
               "--quiet", "--no-plot",
               "--set", f"hopper.diameter={geo['diameter']}", "--set", f"hopper.height={geo['height']}",
               "--set", f"particles.count={geo['count']}", "--set", f"fill.rate={rate}",
               "--set", f"time.open={fill_time}", "--set", f"time.stop={fill_time + 0.01}",
               "--set", "output.snapshot_interval=0", "--set", "simulation.threads=2"]
    for setting in EQUAL_PHYSICS:
        command += ["--set", setting]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    rows = list(csv.DictReader(open(out / "snapshots.csv")))
    static = next(r for r in rows if r["label"] == "static")
    shutil.copy(out / static["particles"], packing)
    return packing


def run_hopperdem(work, geo, packing, steps, threads, physics, binary=HOPPERDEM, label="hopperdem", dt=DT,
                  precision="double"):
    out = work / f"{label}-{threads}"
    command = [str(binary), "run", str(ROOT / "examples" / "paper-3d-ff.toml"), "--out", str(out),
               "--quiet", "--no-plot",
               "--set", "fill.method=file", "--set", f"particles.file={packing}",
               "--set", f"hopper.diameter={geo['diameter']}", "--set", f"hopper.height={geo['height']}",
               "--set", f"time.step={dt}", "--set", "time.open=0", "--set", f"time.stop={steps * dt}",
               "--set", f"discharge.rate_skip={steps * dt / 2}",  # all codes: the second half
               "--set", "output.snapshot_interval=0", "--set", "output.snapshot_csv=false",
               # the same work as LAMMPS and LIGGGHTS: no coarse-grained fields (issue 30: with them
               # hopperdem did 6.7 M particle-steps/s here, without them 11.3 M)
               "--set", "fields.enabled=false",
               "--set", f"simulation.threads={threads}"]
    if precision != "double":  # a baseline binary from before the setting runs double only
        command += ["--set", f"simulation.precision={precision}"]
    for setting in physics:
        command += ["--set", setting]
    start = time.monotonic()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - start
    summary = json.load(open(out / "summary.json"))
    if "fields" in summary or any(p.name.startswith("fields") for p in out.iterdir()):
        sys.exit(f"{out}: hopperdem sampled the coarse-grained fields: not the work the other codes do")
    return {"particle_steps_per_second": summary["performance"]["particle_steps_per_second"],
            "discharge_rate": summary["discharge"]["mean_rate"], "wall_seconds": wall}


LAMMPS_INPUT = """# Discharge of a flat-bottomed cylindrical hopper from a settled packing (hopperdem bench/compare)
units lj
atom_style sphere
boundary f f f
newton off
comm_modify vel yes
read_data {data}
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
pair_style gran/hooke/history {kn} NULL {gamman} NULL {mu} 1
pair_coeff * *
timestep {dt}
fix gravity all gravity 1.0 vector 0 0 -1
fix integrate all nve/sphere
# walls: the cylinder, the annular base from B/2 to D/2 (a nearly flat cone) and the orifice channel
region side cylinder z 0 0 {radius} 0.01 {height} side in open 1 open 2
region base cone z 0 0 {orifice_radius} {radius} 0 0.01 side in open 1 open 2
region channel cylinder z 0 0 {orifice_radius} -30 0 side in open 2
region hopper union 3 side base channel
fix walls all wall/gran/region hooke/history {kn} NULL {gamman} NULL {mu_w} 1 region hopper
region sink block INF INF INF INF -30 -3 side in
fix sink all evaporate 10 100000 sink 4357
# the mass above the outlet plane: discharged mass as hopperdem counts it (at the outlet, not at the sink)
region above block INF INF INF INF 0 INF side in
variable m equal mass(all,above)
thermo_style custom step atoms v_m
thermo 100
run {steps}
"""


LIGGGHTS_INPUT = """# Discharge of a flat-bottomed cylindrical hopper from a settled packing (hopperdem bench/compare)
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units lj
read_data {data}
neighbor 0.3 bin
neigh_modify delay 0
# type 1: particles, type 2: walls
fix m1 all property/global kn peratomtypepair 2 {kn} {kn} {kn} {kn}
fix m2 all property/global kt peratomtypepair 2 {kt} {kt} {kt} {kt}
fix m3 all property/global gamman peratomtypepair 2 {gamman} {gamman} {gamman} {gamman}
fix m4 all property/global gammat peratomtypepair 2 {gammat} {gammat} {gammat} {gammat}
fix m5 all property/global coefficientFriction peratomtypepair 2 {mu} {mu_w} {mu_w} {mu_w}
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
timestep {dt}
fix gravity all gravity 1.0 vector 0.0 0.0 -1.0
fix side all wall/gran model hooke/stiffness tangential history primitive type 2 zcylinder {radius} 0.0 0.0
fix base all mesh/surface file {stl} type 2
fix basewall all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 meshes base
fix integrate all nve/sphere
region sink block INF INF INF INF -31 -3 units box
region above block INF INF INF INF 0 INF units box
variable m equal mass(all,above)
thermo_style custom step atoms v_m
thermo 100
# particles 3 sigma below the outlet are deleted between chunks of 100 steps
variable chunk loop {chunks}
label again
run 100
delete_atoms region sink
next chunk
jump SELF again
"""


def annulus_stl(path, inner, outer, segments=64):
    """The flat base from B/2 to D/2 as triangles (LIGGGHTS needs a mesh for a base with a hole)."""
    with open(path, "w") as out:
        out.write("solid base\n")
        for k in range(segments):
            a0, a1 = 2 * math.pi * k / segments, 2 * math.pi * (k + 1) / segments
            ring = [(inner, a0), (outer, a0), (outer, a1), (inner, a1)]
            points = [(rad * math.cos(a), rad * math.sin(a)) for rad, a in ring]
            for triangle in ((points[0], points[1], points[2]), (points[0], points[2], points[3])):
                out.write(" facet normal 0 0 1\n  outer loop\n")
                for x, y in triangle:
                    out.write(f"   vertex {x} {y} 0\n")
                out.write("  endloop\n endfacet\n")
        out.write("endsolid base\n")


def parse_log(log):
    """Particle-steps per second over the timed loops and the discharge rate over the second half
    (the fall of the mass above the outlet plane, as hopperdem counts discharge)."""
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", log)
    seconds = sum(float(t) for t, _, _ in loops)
    particle_steps = sum(int(m) * int(k) for _, m, k in loops)
    table = {}
    for line in log.splitlines():
        fields = line.split()
        if len(fields) == 3 and fields[0].isdigit() and fields[1].isdigit():
            table[int(fields[0])] = float(fields[2])
    steps = sorted(table)
    half = [s for s in steps if s >= steps[-1] / 2]
    rate = (table[half[0]] - table[half[-1]]) / ((half[-1] - half[0]) * DT) if len(half) > 1 else None
    return {"particle_steps_per_second": particle_steps / seconds, "discharge_rate": rate}


def run_liggghts(work, geo, packing, steps, ranks):
    data, script, stl = work / "packing-liggghts.data", work / "in.liggghts", work / "base.stl"
    lammps_data(packing, data, geo, types=2)
    annulus_stl(stl, geo["orifice"] / 2, geo["diameter"] / 2)
    script.write_text(LIGGGHTS_INPUT.format(data=data, kn=K_N, kt=2 / 7 * K_N, gamman=GAMMA_N, gammat=GAMMA_T,
                                            mu=MU, mu_w=MU_W, dt=DT, radius=geo["diameter"] / 2, stl=stl,
                                            chunks=steps // 100))
    command = ["liggghts", "-in", str(script), "-log", str(work / f"liggghts-{ranks}.log")]
    if ranks > 1:
        command = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + command
    start = time.monotonic()
    # LIGGGHTS crashes writing its mesh report with -screen none: the screen goes to /dev/null
    subprocess.run(command, check=True, cwd=work, stdout=subprocess.DEVNULL)
    result = parse_log((work / f"liggghts-{ranks}.log").read_text())
    result["wall_seconds"] = time.monotonic() - start
    return result


def lammps_data(packing, path, geo, types=1):
    rows = list(csv.DictReader(open(packing)))
    r, h = geo["diameter"] / 2 + 1, geo["height"] + 5
    with open(path, "w") as out:
        out.write(f"hopper packing from hopperdem\n\n{len(rows)} atoms\n{types} atom types\n\n")
        out.write(f"{-r} {r} xlo xhi\n{-r} {r} ylo yhi\n-31 {h} zlo zhi\n\nAtoms\n\n")
        for k, row in enumerate(rows, 1):
            out.write(f"{k} 1 {row['diameter']} {DENSITY} {row['x']} {row['y']} {row['z']}\n")


def run_lammps(work, geo, packing, steps, ranks):
    data, script = work / "packing.data", work / "in.hopper"
    lammps_data(packing, data, geo)
    script.write_text(LAMMPS_INPUT.format(data=data, kn=K_N, gamman=GAMMA_N, mu=MU, mu_w=MU_W, dt=DT,
                                          radius=geo["diameter"] / 2, orifice_radius=geo["orifice"] / 2,
                                          height=geo["height"] + 4, steps=steps))
    command = ["lmp", "-in", str(script), "-log", str(work / f"lammps-{ranks}.log"), "-screen", "none"]
    if ranks > 1:
        command = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + command
    start = time.monotonic()
    subprocess.run(command, check=True, cwd=work)
    wall = time.monotonic() - start
    result = parse_log((work / f"lammps-{ranks}.log").read_text())
    result["wall_seconds"] = wall
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs of each code, interleaved; the fastest counts (the machine is shared)")
    parser.add_argument("--baseline", type=Path, help="another hopperdem binary: SPEC's model run with it too")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--work", type=Path, default=ROOT / "results" / "compare")
    args = parser.parse_args()
    ensure_installed()
    if not HOPPERDEM.exists():
        subprocess.run(["bash", str(ROOT / "scripts" / "setup.sh")], check=True)
    geo = geometry(args.scale)
    work = args.work / f"scale-{args.scale:g}"
    work.mkdir(parents=True, exist_ok=True)
    packing = settle(work, geo)
    n = sum(1 for _ in open(packing)) - 1
    def hopperdem(precision, physics=EQUAL_PHYSICS, label="hopperdem", dt=DT, binary=HOPPERDEM):
        return lambda w, g, p, s, t: run_hopperdem(w, g, p, s, t, physics, binary, f"{label}-{precision}", dt,
                                                   precision)
    spec_step = SPEC_STEP / math.sqrt(max(args.scale, 1.0))
    # (code, law, tangential, precision, runner); the other codes run in double
    runs = [("hopperdem", "hooke", "linear", "double", hopperdem("double")),
            ("hopperdem", "hooke", "linear", "mixed", hopperdem("mixed")),
            ("lammps", "hooke", "linear", "double", run_lammps),
            ("liggghts", "hooke", "linear", "double", run_liggghts)]
    # SPEC's CI law from the Hooke packing: in the paper's hopper the Hooke overlaps are small;
    # in a deeper bed they are not (0.2 sigma at 100 layers), and the CI law there blows up.
    spec = args.scale <= 1.0
    if spec:
        for precision in ("double", "mixed"):
            runs.append(("hopperdem", "ci", "mindlin", precision,
                         hopperdem(precision, SPEC_MODEL, "hopperdem-spec", spec_step)))
    if args.baseline and spec:
        runs.append(("baseline", "ci", "mindlin", "double",
                     hopperdem("double", SPEC_MODEL, "baseline-spec", spec_step, args.baseline)))
    records = []
    for threads in args.threads:
        best = {}
        for attempt in range(args.repeat):
            for code, law, tangential, precision, runner in runs:
                result = runner(work, geo, packing, args.steps, threads)
                print(f"{code:10s} {law:5s} {tangential:7s} {precision:6s} {threads} thread(s), run {attempt + 1}: "
                      f"{result['particle_steps_per_second']:.3g} particle-steps/s, "
                      f"discharge rate {result['discharge_rate'] or float('nan'):.1f}", flush=True)
                key = (code, tangential, precision)
                if key not in best or result["particle_steps_per_second"] > best[key]["particle_steps_per_second"]:
                    best[key] = {"code": code, "threads": threads, "law": law, "tangential": tangential,
                                 "precision": precision, "particles": n, "runs": args.repeat, **result}
        records += best.values()
    print(f"\n{n} spheres, D = {geo['diameter']:g}, B = {geo['orifice']:g}, {args.steps} steps of {DT}"
          f"{f', fastest of {args.repeat} interleaved runs each' if args.repeat > 1 else ''}")
    print(f"{'code':10s} {'model':13s} {'precision':9s} {'threads':>7s} {'particle-steps/s':>17s} "
          f"{'double/it':>10s} {'mixed/it':>9s} {'rate W':>8s}")
    for r in records:
        # hopperdem in each precision against the same physics at the same thread count
        def ratio(precision):
            ours = [x for x in records if x["code"] == "hopperdem" and x["threads"] == r["threads"]
                    and x["tangential"] == r["tangential"] and x["precision"] == precision]
            return ours[0]["particle_steps_per_second"] / r["particle_steps_per_second"] if ours else float("nan")
        print(f"{r['code']:10s} {r['law'] + '+' + r['tangential']:13s} {r['precision']:9s} {r['threads']:7d} "
              f"{r['particle_steps_per_second']:17.4g} {ratio('double'):10.2f} {ratio('mixed'):9.2f} "
              f"{(r['discharge_rate'] or float('nan')):8.1f}")
    if args.json:
        args.json.write_text(json.dumps([{k: r[k] for k in ("code", "threads", "law", "tangential", "precision",
                                                           "particles",
                                                           "runs", "particle_steps_per_second", "discharge_rate",
                                                           "wall_seconds")}
                                         for r in records], indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
