#!/usr/bin/env bash
# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer, then each libFuzzer
# target for FUZZ_SECONDS (default 20) on the corpus in fuzz/corpus/ (clang from Debian).
# Any error report, crash, leak, hang or failed test fails the script.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null  # the packages the normal build needs

bash scripts/install-packages.sh clang libclang-rt-14-dev libomp-14-dev

# Without MPI: OpenMPI's own allocations would fill LeakSanitizer's report (the ranks' tests run in
# the normal build).
cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DHOPPERDEM_SANITIZE=ON -DHOPPERDEM_FUZZ=ON -DHOPPERDEM_BUILD_BENCHMARKS=OFF -DHOPPERDEM_MPI=OFF >/dev/null
cmake --build build-sanitize

# The fast suite but for the tests that repeat whole runs from many checkpoints: under the
# sanitizers they took 4 of its 8 minutes, and the same runs, checkpoints and resumes are
# sanitized once each in the rest (Resume.*, Reproducible.EveryOutput*, CommandLine.*).
echo "== the fast test suite under ASan + UBSan"
ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)" -LE validation \
  -E 'ResumedFromAnyInstant|SignalCheckpointsAndResume|KilledRunResumes|Mesh/Resume.InEachPhase'

seconds="${FUZZ_SECONDS:-20}"
for target in scenario particle_csv checkpoint; do
  echo "== fuzz_$target for ${seconds} s"
  found=$(mktemp -d)  # new inputs go here; the corpus in the repository stays as it is
  # -timeout: an input that takes 10 s is a hang; a crashing input is kept as $found/crash-*
  if ! ./build-sanitize/fuzz/fuzz_$target -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$found/" "$found" "fuzz/corpus/$target" >"$found/log" 2>&1; then
    cat "$found/log"
    echo "fuzz_$target failed; the input is in $found (add it to fuzz/corpus/$target once fixed)"
    exit 1
  fi
  tail -n 1 "$found/log"
  rm -rf "$found"
done
