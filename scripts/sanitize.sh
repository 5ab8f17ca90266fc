#!/usr/bin/env bash
# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer, then each libFuzzer
# target for FUZZ_SECONDS (default 20) on the corpus in fuzz/corpus/ (clang from Debian).
# Any error report, crash, leak, hang or failed test fails the script.
#   bash scripts/sanitize.sh [build|test|fuzz]...   # the steps, in order (default: all three)
# What runs here (README, "Tests"): the unit tests and the command-line tests, each checkpoint
# and resume at least once. Not here: the Python module and its tests (Python would need the
# sanitizers' runtime preloaded), the validation label, and the tests that repeat a run many
# times over (listed below), whose code the shorter ones run.
set -euo pipefail
cd "$(dirname "$0")/.."
steps=("$@")
[ ${#steps[@]} -gt 0 ] || steps=(build test fuzz)

for step in "${steps[@]}"; do
  case "$step" in
  build)
    bash scripts/setup.sh --packages-only  # the packages the normal build needs
    bash scripts/install-packages.sh clang libclang-rt-14-dev libomp-14-dev
    # Without MPI: OpenMPI's own allocations would fill LeakSanitizer's report (the ranks' tests
    # run in the normal build). Line tables only: what the sanitizers' reports need (a
    # line per frame). Not -O1: clang 14 took over 16 minutes on each pair kernel at -O1.
    cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
      "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only -DNDEBUG" \
      -DHOPPERDEM_SANITIZE=ON -DHOPPERDEM_FUZZ=ON -DHOPPERDEM_BUILD_BENCHMARKS=OFF -DHOPPERDEM_MPI=OFF >/dev/null
    cmake --build build-sanitize
    ;;
  test)
    # Left to the normal build's run (the fast suite) are the tests that repeat whole runs, under
    # the sanitizers 5 to 50 s each, whose every code path a shorter test runs sanitized:
    # resumes from many checkpoints or every phase of each model (the 2D and 3D hoppers'
    # Dimensions/Resume.InterruptedAgainAndAgain* and CommandLine.* resume once each; the
    # fuzzer reads damaged checkpoints), the same bytes on 1 to 4 threads (Threads.*3D and the
    # two-thread tests stay), a drum turned for many turns (Drum.* shorter tests stay), the
    # plotting script (Python only).
    echo "== the fast test suite under ASan + UBSan"
    ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)" -LE validation \
      -E 'ResumedFromAnyInstant|SignalCheckpointsAndResume|KilledRunResumes|Resume.InEachPhase|^(Mesh|Periodic|Chute|MovingWalls|Cohesion|Mixed|Rolling)/Resume\.|ResultsIndependentOfThreadCount2D|^Fast/Reproducible\.|Drum.ATurningBedLeansWithTheRotation|^PlotScript\.'
    ;;
  fuzz)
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
    ;;
  *)
    echo "sanitize.sh: unknown step '$step' (build, test or fuzz)" >&2
    exit 2
    ;;
  esac
done
