#!/usr/bin/env bash
# quickstart.sh demo  - install dependencies, build, open the GUI on the bundled default
# quickstart.sh test  - install dependencies, build, run the whole test suite (ctest)
# quickstart.sh sanitize - the sanitizer build (clang, ASan + UBSan, libFuzzer; no GUI) of the
#                       core tests and a short run of every fuzz target (tests/fuzz); its own tree
# Both are idempotent: a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-demo}"
shift || true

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
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$BUILD_DIR" -j"$JOBS"

case "$mode" in
  demo)
    exec "$BUILD_DIR/app/pointdrape" "$@"
    ;;
  test)
    # The GUI tests need a display: xvfb-run gives them one; render tests use EGL surfaceless.
    (cd "$BUILD_DIR" && xvfb-run -a -s "-noreset -screen 0 1600x1000x24" ctest --output-on-failure -j"$JOBS" "$@")
    ;;
  sanitize)
    # A second tree (clang, ASan + UBSan, libFuzzer coverage; no GUI): the core tests and a
    # short run of every fuzz target. Not part of `test` until its time on a clean clone is
    # measured against CI's limit: a cold clang build took about a minute per file on the
    # loaded 2-core host (docs/BENCHMARKS.md, Fuzzing and sanitizers).
    SAN_DIR="${POINTDRAPE_SANITIZE_BUILD_DIR:-build-sanitize}"
    if ! command -v clang++ >/dev/null; then
      echo "quickstart: the sanitizer build needs clang (Debian: clang-14 libclang-rt-14-dev libomp-14-dev)" >&2
      exit 1
    fi
    if [ ! -f "$SAN_DIR/CMakeCache.txt" ]; then
      CC=clang CXX=clang++ cmake -S . -B "$SAN_DIR" -DCMAKE_BUILD_TYPE=Release -DPOINTDRAPE_GUI=OFF -DPOINTDRAPE_FUZZ=ON
    fi
    cmake --build "$SAN_DIR" -j"$JOBS"
    # shellcheck source=../tests/sanitizers/env.sh
    (. tests/sanitizers/env.sh && cd "$SAN_DIR" && ctest --output-on-failure -j"$JOBS" "$@")
    ;;
  *)
    echo "usage: $0 demo|test|sanitize" >&2; exit 2;;
esac
