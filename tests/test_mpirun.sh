#!/usr/bin/env bash
# `mpirun -np P hopperdem run` against the same run as one process: the same files with the
# same columns, every particle inserted, the discharge rate within 8 % (600 discs: runs that
# differ by rounding scatter by ~3 %; the paper's 3D hopper is compared in docs/scaling.md), a
# bad input refused once with the one-process message and code; a killed rank ends the run and
# its checkpoint resumes on other rank counts.
# Usage: test_mpirun.sh HOPPERDEM MPIEXEC SCENARIO
set -euo pipefail
binary=$1 mpiexec=$2 scenario=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
settings=(--quiet --no-plot --set particles.count=600 --set time.open=30 --set time.stop=45
          --set output.snapshot_interval=5 --set simulation.threads=1)

"$binary" run "$scenario" --out "$work/one" "${settings[@]}" >/dev/null
for ranks in 2 3; do
  "$mpiexec" -np "$ranks" --oversubscribe --allow-run-as-root "$binary" run "$scenario" --out "$work/$ranks" \
    "${settings[@]}" >"$work/$ranks.log"
  # one report, from rank 0
  [ "$(grep -c '^discharge rate' "$work/$ranks.log")" -eq 1 ] || { cat "$work/$ranks.log"; exit 1; }
  # the same files, but each snapshot's .vtp as a .pvtp with one piece per rank
  diff <(cd "$work/one" && find . -type f | sort) \
       <(cd "$work/$ranks" && find . -type f | grep -Ev '_[0-9]+\.vtp$' | sed 's/\.pvtp$/.vtp/' | sort)
  for index in "$work/$ranks"/snapshots/*.pvtp; do
    [ "$(grep -c '<Piece Source=' "$index")" -eq "$ranks" ] || { cat "$index"; exit 1; }
    for piece in $(grep -o 'Source="[^"]*"' "$index" | cut -d'"' -f2); do
      [ -s "$work/$ranks/snapshots/$piece" ] || { echo "missing piece $piece"; exit 1; }
    done
  done
  grep -q 'snapshots/snapshot_00001.pvtp' "$work/$ranks/particles.pvd"
  for table in timeseries discharge slices wall_stress snapshots; do
    diff <(head -1 "$work/one/$table.csv") <(head -1 "$work/$ranks/$table.csv")
  done
  /usr/bin/python3 - "$work/one/summary.json" "$work/$ranks/summary.json" "$ranks" <<'PY'
import json, sys
one, many = (json.load(open(p)) for p in sys.argv[1:3])
ranks = int(sys.argv[3])
assert many["parallel"]["ranks"] == ranks, many["parallel"]
assert many["particles"]["inserted"] == one["particles"]["inserted"], (many["particles"], one["particles"])
w1, wp = one["discharge"]["mean_rate"], many["discharge"]["mean_rate"]
assert abs(wp / w1 - 1) < 0.08, f"W = {wp} on {ranks} ranks, {w1} on one"
print(f"{ranks} ranks: W = {wp:.4g} against {w1:.4g} on one process ({100 * (wp / w1 - 1):+.2f} %)")
PY
done

# A rank killed: the whole run ends with mpirun's message; its last checkpoint (written on 3
# ranks) resumes on 2 ranks, on 4 and as one process, each to the end of the same run.
mpi=("$mpiexec" --oversubscribe --allow-run-as-root)
"${mpi[@]}" -np 3 "$binary" run "$scenario" --out "$work/killed" "${settings[@]}" --checkpoint-every 5 \
  >"$work/killed.log" 2>&1 &
launcher=$!
for _ in $(seq 600); do [ -f "$work/killed/checkpoint.bin" ] && break; sleep 0.1; done
[ -f "$work/killed/checkpoint.bin" ] || { echo "no checkpoint after 60 s"; exit 1; }
victim=$(pgrep -f -- "--out $work/killed" | grep -v "^$launcher\$" | tail -1)
kill -9 "$victim"
set +e
wait "$launcher"
code=$?
set -e
[ "$code" -ne 0 ] || { echo "mpirun exited 0 with a rank killed"; exit 1; }
grep -q "signal 9" "$work/killed.log" || { cat "$work/killed.log"; exit 1; }
for resumed in 2 4 1; do
  cp -r "$work/killed" "$work/resumed-$resumed"
  if [ "$resumed" -eq 1 ]; then "$binary" resume "$work/resumed-$resumed" --quiet --no-plot >/dev/null
  else "${mpi[@]}" -np "$resumed" "$binary" resume "$work/resumed-$resumed" --quiet --no-plot >/dev/null; fi
  /usr/bin/python3 - "$work/one/summary.json" "$work/resumed-$resumed/summary.json" "$resumed" <<'PY'
import json, sys
one, resumed = (json.load(open(p)) for p in sys.argv[1:3])
assert resumed["status"] == "finished" and resumed["resumed_at"], resumed.get("status")
assert resumed["phases"]["end"] == one["phases"]["end"]
w1, wr = one["discharge"]["mean_rate"], resumed["discharge"]["mean_rate"]
assert abs(wr / w1 - 1) < 0.08, f"W = {wr} resumed on {sys.argv[3]}, {w1} in one process"
print(f"killed on 3 ranks, resumed on {sys.argv[3]} at t = {resumed['resumed_at'][0]:.3g}: W = {wr:.4g} ({100 * (wr / w1 - 1):+.2f} %)")
PY
done

# A bad value: refused by every rank, reported once, exit code 1 as on one process.
set +e
"$mpiexec" -np 2 --oversubscribe --allow-run-as-root "$binary" run "$scenario" --out "$work/bad" \
  --set hopper.orifice=-1 >"$work/bad.log" 2>&1
code=$?
set -e
[ "$code" -eq 1 ] || { echo "exit code $code, expected 1"; cat "$work/bad.log"; exit 1; }
[ "$(grep -c '^error:' "$work/bad.log")" -eq 1 ] || { cat "$work/bad.log"; exit 1; }
echo "bad input refused once with exit code 1"
