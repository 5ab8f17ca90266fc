#!/usr/bin/python3
"""hopperdem against LAMMPS (and LIGGGHTS when it can run the problem), same problem, one invocation.

The problem: the discharge of a 3D flat-bottomed cylindrical hopper (D = 14, B = 9 by default;
--scale multiplies D and the particle count), Hooke normal force with tangential history,
mu = 0.6, mu_w = 0.3, k_n = 500, normal damping ratio 0.5, dt = 0.001, starting from one
settled packing that hopperdem makes once (fill.method = file for hopperdem, read_data for
LAMMPS), discharged for --steps steps. Printed: particle-steps per second of each code with
1 and 2 threads/ranks, their ratios, and the discharge rates side by side.

    /usr/bin/python3 bench/compare/compare.py [--steps N] [--scale S] [--json FILE]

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
DENSITY = 6.0 / math.pi  # a sphere of diameter 1 has mass 1 (SPEC section 1)


def ensure_installed():
    missing = [p for p, exe in (("lammps", "lmp"), ("liggghts", "liggghts")) if not shutil.which(exe)]
    if missing:
        sudo = [] if os.geteuid() == 0 else ["sudo"]
        subprocess.run(sudo + ["apt-get", "update", "-qq"], check=True)
        subprocess.run(sudo + ["apt-get", "install", "-y", "-qq"] + missing, check=True,
                       env=dict(os.environ, DEBIAN_FRONTEND="noninteractive"))


def geometry(scale):
    return {"diameter": 14.0 * scale, "orifice": 9.0, "count": int(round(8000 * scale ** 3)),
            "height": 50.0 * scale}


def settle(work, geo):
    """A settled Hooke packing made by hopperdem (filled gradually, gate closed)."""
    out = work / "settle"
    packing = work / "packing.csv"
    if packing.exists():
        return packing
    fill_time = geo["count"] / 200.0 + 5
    subprocess.run([str(HOPPERDEM), "run", str(ROOT / "examples" / "paper-3d-ff.toml"), "--out", str(out),
                    "--quiet", "--no-plot",
                    "--set", "contact.law=hooke", "--set", "contact.wall_model=plane",
                    "--set", f"hopper.diameter={geo['diameter']}", "--set", f"hopper.height={geo['height']}",
                    "--set", f"particles.count={geo['count']}",
                    "--set", f"time.open={fill_time}", "--set", f"time.stop={fill_time + 0.01}",
                    "--set", "output.snapshot_interval=0", "--set", "simulation.threads=2"],
                   check=True, stdout=subprocess.DEVNULL)
    rows = list(csv.DictReader(open(out / "snapshots.csv")))
    static = next(r for r in rows if r["label"] == "static")
    shutil.copy(out / static["particles"], packing)
    return packing


def run_hopperdem(work, geo, packing, steps, threads):
    out = work / f"hopperdem-{threads}"
    start = time.monotonic()
    subprocess.run([str(HOPPERDEM), "run", str(ROOT / "examples" / "paper-3d-ff.toml"), "--out", str(out),
                    "--quiet", "--no-plot",
                    "--set", "fill.method=file", "--set", f"particles.file={packing}",
                    "--set", "contact.law=hooke", "--set", "contact.wall_model=plane",
                    "--set", f"hopper.diameter={geo['diameter']}", "--set", f"hopper.height={geo['height']}",
                    "--set", "time.open=0", "--set", f"time.stop={steps * DT}",
                    "--set", f"discharge.rate_skip={steps * DT / 2}",  # both codes: the second half
                    "--set", "output.snapshot_interval=0", "--set", "output.snapshot_csv=false",
                    "--set", f"simulation.threads={threads}"],
                   check=True, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - start
    summary = json.load(open(out / "summary.json"))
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
variable m equal mass(all)
thermo_style custom step atoms v_m
thermo 100
run {steps}
"""


def lammps_data(packing, path, geo):
    rows = list(csv.DictReader(open(packing)))
    r, h = geo["diameter"] / 2 + 1, geo["height"] + 5
    with open(path, "w") as out:
        out.write(f"hopper packing from hopperdem\n\n{len(rows)} atoms\n1 atom types\n\n")
        out.write(f"{-r} {r} xlo xhi\n{-r} {r} ylo yhi\n-31 {h} zlo zhi\n\nAtoms # sphere\n\n")
        for k, row in enumerate(rows, 1):
            out.write(f"{k} 1 {row['diameter']} {DENSITY} {row['x']} {row['y']} {row['z']}\n")


def run_lammps(work, geo, packing, steps, ranks):
    data, script = work / "packing.data", work / "in.hopper"
    lammps_data(packing, data, geo)
    gamman = 2 * 0.5 * math.sqrt(K_N / 0.43)  # damping ratio 0.5 for the mean pair (m_eff = 0.43)
    script.write_text(LAMMPS_INPUT.format(data=data, kn=K_N, gamman=gamman, mu=MU, mu_w=MU_W, dt=DT,
                                          radius=geo["diameter"] / 2, orifice_radius=geo["orifice"] / 2,
                                          height=geo["height"] + 4, steps=steps))
    command = ["lmp", "-in", str(script), "-log", str(work / f"lammps-{ranks}.log"), "-screen", "none"]
    if ranks > 1:
        command = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + command
    start = time.monotonic()
    subprocess.run(command, check=True, cwd=work)
    wall = time.monotonic() - start
    log = (work / f"lammps-{ranks}.log").read_text()
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", log).group(1))
    table = [line.split() for line in log.splitlines() if re.match(r"^\s+\d+\s+\d+\s+[0-9.eE+-]+\s*$", line)]
    steps_column = [int(t[0]) for t in table]
    atoms = [int(t[1]) for t in table]
    mass = [float(t[2]) for t in table]
    particle_steps = sum(a * (s1 - s0) for a, s0, s1 in zip(atoms, steps_column, steps_column[1:]))
    half = [(s, m) for s, m in zip(steps_column, mass) if s >= steps_column[-1] / 2]  # the second half
    rate = (half[0][1] - half[-1][1]) / ((half[-1][0] - half[0][0]) * DT) if len(half) > 1 else None
    return {"particle_steps_per_second": particle_steps / loop, "discharge_rate": rate, "wall_seconds": wall}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--scale", type=float, default=1.0)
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
    records = []
    for threads in (1, 2):
        for code, runner in (("hopperdem", run_hopperdem), ("lammps", run_lammps)):
            result = runner(work, geo, packing, args.steps, threads)
            records.append({"code": code, "threads": threads, "law": "hooke/history", "particles": n, **result})
            print(f"{code:10s} {threads} thread(s): {result['particle_steps_per_second']:.3g} particle-steps/s, "
                  f"discharge rate {result['discharge_rate'] or float('nan'):.1f}", flush=True)
    print(f"\n{n} spheres, D = {geo['diameter']:g}, B = {geo['orifice']:g}, {args.steps} steps of {DT}")
    print(f"{'code':10s} {'threads':>7s} {'particle-steps/s':>17s} {'vs LAMMPS':>10s} {'rate W':>8s}")
    for r in records:
        lammps = next(x for x in records if x["code"] == "lammps" and x["threads"] == r["threads"])
        ratio = r["particle_steps_per_second"] / lammps["particle_steps_per_second"]
        print(f"{r['code']:10s} {r['threads']:7d} {r['particle_steps_per_second']:17.4g} {ratio:10.2f} "
              f"{(r['discharge_rate'] or float('nan')):8.1f}")
    print("LIGGGHTS: installed, but not run: its walls need a mesh for the base with an orifice (not done yet)")
    if args.json:
        args.json.write_text(json.dumps([{k: r[k] for k in ("code", "threads", "law", "particles",
                                                           "particle_steps_per_second", "discharge_rate")}
                                         for r in records], indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
