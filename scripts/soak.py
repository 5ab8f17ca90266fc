#!/usr/bin/python3
"""Soak test: 10^6 steps of a continuously fed hopper (examples/soak-2d.toml: insertion and
removal all the way) while the process's resident memory is sampled. Memory must stay flat:
only the outputs held for atomic rewriting (discharge and time-series rows) may grow, and the
script reports that growth beside the memory.

    /usr/bin/python3 scripts/soak.py [--out results/soak] [--set key=value]...

Writes OUT/memory.csv (wall seconds, resident kB), OUT/memory.png and prints a summary;
exits 1 if resident memory grew by more than 5 % + 2 MB between the first and last tenth.
"""
import argparse
import csv
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def resident_kb(pid: int) -> int | None:
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "soak")
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    args = parser.parse_args()
    run_dir = args.out / "run"
    command = [str(ROOT / "build" / "hopperdem"), "run", str(ROOT / "examples" / "soak-2d.toml"), "--out",
               str(run_dir), "--quiet", "--no-plot"]
    for override in args.overrides:
        command += ["--set", override]
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    samples = []
    while process.poll() is None:
        kb = resident_kb(process.pid)
        if kb is not None:
            samples.append((time.monotonic() - start, kb))
        time.sleep(0.25)
    report = process.stdout.read()
    if process.returncode != 0:
        print(report)
        print(f"error: the soak run failed with exit code {process.returncode}", file=sys.stderr)
        return 1
    with open(args.out / "memory.csv", "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["wall_seconds", "resident_kb"])
        writer.writerows(samples)

    tenth = max(1, len(samples) // 10)
    first = max(kb for _, kb in samples[:tenth])
    last = max(kb for _, kb in samples[-tenth:])
    peak = max(kb for _, kb in samples)
    outputs_kb = sum((run_dir / name).stat().st_size for name in ("discharge.csv", "timeseries.csv")) / 1024
    print(report.rstrip())
    print(f"resident memory: first tenth {first / 1024:.1f} MB, last tenth {last / 1024:.1f} MB, peak "
          f"{peak / 1024:.1f} MB ({len(samples)} samples over {samples[-1][0]:.0f} s)")
    print(f"rows held for the outputs at the end: {outputs_kb / 1024:.2f} MB (discharge.csv + timeseries.csv)")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sys.path.insert(0, str(ROOT / "scripts"))
    from plot_run import save_figure
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.plot([t for t, _ in samples], [kb / 1024 for _, kb in samples])
    ax.set_xlabel("wall-clock time [s]")
    ax.set_ylabel("resident memory [MB]")
    ax.set_ylim(0, peak / 1024 * 1.2)
    ax.set_title("Soak: 10⁶ steps of a fed 2D hopper (insertion and removal)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, args.out / "memory.png", dpi=110)

    grew = last - first
    if grew > 0.05 * first + 2048:
        print(f"error: resident memory grew by {grew / 1024:.1f} MB", file=sys.stderr)
        return 1
    print(f"flat: grew by {grew / 1024:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
