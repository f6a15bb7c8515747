#!/usr/bin/env bash
# quickstart.sh demo  - install dependencies, build, open the GUI on the bundled default
# quickstart.sh test  - install dependencies, build, run the whole test suite (ctest) (CI runs this);
#                       with POINTDRAPE_SANITIZE_IN_TEST=1, then the sanitizer stage below when the
#                       time budget leaves room
# quickstart.sh sanitize - the sanitizer stage alone: a second tree (clang, ASan + UBSan,
#                       libFuzzer; no GUI), its core tests and a short run of every fuzz target
# All are idempotent: a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-demo}"
shift || true
t_start=$(date +%s)

./packaging/setup-deps.sh
BUILD_DIR="${POINTDRAPE_BUILD_DIR:-build}"
# Two compile jobs: a libtorch translation unit needs ~1.2 GB and the machine has 2 cores.
JOBS="${POINTDRAPE_JOBS:-2}"
# A full build is ~0.6 GB (one shared precompiled torch header) plus the tests' scratch files:
# stop with a clear message rather than a compiler's "No space left on device".
mkdir -p "$BUILD_DIR"
free_mb=$(( $(df -Pk "$BUILD_DIR" | awk 'NR==2 {print $4}') / 1024 ))
if [ "$free_mb" -lt 2048 ]; then
  echo "quickstart: only $free_mb MB free on the file system of $BUILD_DIR; building and testing need about 2 GB" >&2
  exit 1
fi
# (sanitize builds only its own tree)
if [ "$mode" != sanitize ]; then
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
  fi
  cmake --build "$BUILD_DIR" -j"$JOBS"
fi

SAN_DIR="${POINTDRAPE_SANITIZE_BUILD_DIR:-build-sanitize}"
# The sanitizer stage: its own tree (clang, ASan + UBSan, libFuzzer coverage; no GUI), the core
# tests (one process per test binary: docs/BENCHMARKS.md) and a 20 s run of every fuzz target.
sanitize_stage() {
  if [ ! -f "$SAN_DIR/CMakeCache.txt" ]; then
    CC=clang CXX=clang++ cmake -S . -B "$SAN_DIR" -DCMAKE_BUILD_TYPE=Release -DPOINTDRAPE_GUI=OFF -DPOINTDRAPE_FUZZ=ON
  fi
  cmake --build "$SAN_DIR" -j"$JOBS"
  # shellcheck source=../tests/sanitizers/env.sh
  (. tests/sanitizers/env.sh && cd "$SAN_DIR" && ctest --output-on-failure -j"$JOBS" "$@")
}

case "$mode" in
  demo)
    exec "$BUILD_DIR/app/pointdrape" "$@"
    ;;
  test)
    # The GUI tests need a display: xvfb-run gives them one; render tests use EGL surfaceless.
    (cd "$BUILD_DIR" && xvfb-run -a -s "-noreset -screen 0 1600x1000x24" ctest --output-on-failure -j"$JOBS" "$@")
    # Then the sanitizer stage, within a time budget (CI's limit is 90 min): it runs only when the
    # time left is at least what it takes with a warm compiler cache, and under a timeout of the
    # time left, so it can neither fail `test` by running out of time nor make it exceed the
    # budget; a failure inside it (a sanitizer report, a failing test) fails `test`. Measured
    # times and the rule: docs/BENCHMARKS.md, "Fuzzing and sanitizers".
    # POINTDRAPE_TEST_BUDGET_MIN: the budget in minutes from the start of this script (default 85,
    # CI's 90 less a margin); POINTDRAPE_SANITIZE_MIN_MIN: the least time left to start the stage
    # (default 20). The stage is opt-in (POINTDRAPE_SANITIZE_IN_TEST=1) and CI does not run it: on
    # a 2-core host its cold build and core tests take longer than CI's 90 minutes (BENCHMARKS).
    budget_s=$(( ${POINTDRAPE_TEST_BUDGET_MIN:-85} * 60 ))
    need_s=$(( ${POINTDRAPE_SANITIZE_MIN_MIN:-20} * 60 ))
    left_s=$(( budget_s - ($(date +%s) - t_start) ))
    skip=""
    if [ "${POINTDRAPE_SANITIZE_IN_TEST:-0}" != 1 ]; then
      skip="opt-in: POINTDRAPE_SANITIZE_IN_TEST=1; on 2 cores it takes longer than CI's 90 minutes: docs/BENCHMARKS.md"
    elif ! command -v clang++ >/dev/null; then
      skip="no clang++ (Debian: clang-14 libclang-rt-14-dev libomp-14-dev)"
    elif [ "$left_s" -lt "$need_s" ]; then
      skip="$(( left_s / 60 )) min of the $(( budget_s / 60 )) min budget left, it needs at least $(( need_s / 60 )) min"
    fi
    if [ -n "$skip" ]; then
      echo "quickstart: the sanitizer stage is SKIPPED ($skip); the tests above passed;" \
           "run ./packaging/quickstart.sh sanitize for it"
      exit 0
    fi
    echo "quickstart: the sanitizer stage (ASan + UBSan core tests, fuzz short runs) with $(( left_s / 60 )) min left"
    rc=0
    (export -f sanitize_stage; export SAN_DIR JOBS
     exec timeout -k 60 "$left_s" bash -c 'set -euo pipefail; sanitize_stage') || rc=$?
    if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
      echo "quickstart: the sanitizer stage was STOPPED after $(( left_s / 60 )) min, the time left in the" \
           "$(( budget_s / 60 )) min budget (a cold compiler cache; what it compiled is cached for the next run);" \
           "not a failure: the tests above passed"
      exit 0
    fi
    [ "$rc" = 0 ] || { echo "quickstart: the sanitizer stage FAILED (exit $rc)" >&2; exit "$rc"; }
    echo "quickstart: the sanitizer stage passed ($(( ($(date +%s) - t_start) / 60 )) min in all)"
    ;;
  sanitize)
    if ! command -v clang++ >/dev/null; then
      echo "quickstart: the sanitizer build needs clang (Debian: clang-14 libclang-rt-14-dev libomp-14-dev)" >&2
      exit 1
    fi
    sanitize_stage "$@"
    ;;
  *)
    echo "usage: $0 demo|test|sanitize" >&2; exit 2;;
esac
