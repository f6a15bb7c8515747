#!/usr/bin/env bash
# Runs the libFuzzer targets (tests/fuzz/fuzz_*.cpp) of a POINTDRAPE_FUZZ build for a set time each,
# from their seed corpora, and prints each one's executions, exec/s and coverage (cov, ft).
#   tests/fuzz/run_fuzzers.sh [--build DIR] [--scratch] TARGET|all SECONDS
#   tests/fuzz/run_fuzzers.sh [--build DIR] --seeds-only
# TARGET is a name without "fuzz_" (npz, image, ...). The corpus grows in DIR/tests/fuzz/corpus/
# (kept between runs; --scratch: a throw-away one, as the ctest runs use); crash, leak and
# timeout reproducers go to DIR/tests/fuzz/artifacts/. No input may take over 1 s (-timeout=1);
# leak detection is on. Exit status 1 when any target found something.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$here/../../build-fuzz"
scratch=0
seeds_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift 2;;
    --scratch) scratch=1; shift;;
    --seeds-only) seeds_only=1; shift;;
    *) break;;
  esac
done
fuzz="$build/tests/fuzz"
[ -d "$fuzz" ] || { echo "run_fuzzers: no $fuzz: configure $build with -DPOINTDRAPE_FUZZ=ON and build it" >&2; exit 2; }
# shellcheck source=../sanitizers/env.sh
. "$here/../sanitizers/env.sh"
export OMP_NUM_THREADS=1
# A smaller quarantine: ASan recycles it in smaller batches (a 25 MB batch took over 1 s on a loaded
# machine, reported as a timeout); use-after-free is still caught for the last 32 MB freed.
export ASAN_OPTIONS="$ASAN_OPTIONS:quarantine_size_mb=32"

# (Re)written when missing, asked for, or when fuzz_make_seeds was built after the last write.
if [ ! -d "$fuzz/seeds" ] || [ "$seeds_only" = 1 ] || { [ -x "$fuzz/fuzz_make_seeds" ] && [ ! -f "$fuzz/seeds/.all" ]; }; then
  rm -rf "$fuzz/seeds.new"
  python3 "$here/make_seeds.py" "$here/../.." "$fuzz/seeds.new"
  # The seeds that need the project's writers (make_seeds.cpp), once that is built.
  if [ -x "$fuzz/fuzz_make_seeds" ]; then "$fuzz/fuzz_make_seeds" "$fuzz/seeds.new" >/dev/null && touch "$fuzz/seeds.new/.all"; fi
  rm -rf "$fuzz/seeds" && mv "$fuzz/seeds.new" "$fuzz/seeds"
fi
[ "$seeds_only" = 1 ] && exit 0

[ $# -eq 2 ] || { echo "usage: $0 [--build DIR] [--scratch] TARGET|all SECONDS" >&2; exit 2; }
if [ "$1" = all ]; then
  targets=$(cd "$fuzz" && ls fuzz_* | grep -v '^fuzz_make_seeds$' | sed 's/^fuzz_//')
else
  targets="$1"
fi
seconds="$2"
status=0
mkdir -p "$fuzz/artifacts" "$fuzz/logs"
for t in $targets; do
  bin="$fuzz/fuzz_$t"
  [ -x "$bin" ] || { echo "run_fuzzers: no target $bin" >&2; status=1; continue; }
  if [ "$scratch" = 1 ]; then
    corpus="$(mktemp -d "${TMPDIR:-/tmp}/pd_fuzz_corpus_$t.XXXXXX")"
  else
    corpus="$fuzz/corpus/$t"; mkdir -p "$corpus"
  fi
  log="$fuzz/logs/$t.log"
  : >"$log"
  # libFuzzer's -timeout is wall-clock: on a loaded machine an input can be descheduled past 1 s.
  # A timeout counts only when its input, re-run alone 3 times, takes over 1 s each time; an
  # unconfirmed one is reported and fuzzing goes on for the rest of the time.
  mkdir -p "$fuzz/seeds/$t"
  end=$(( $(date +%s) + seconds ))
  execs=0 spurious=0 result=ok
  while :; do
    left=$(( end - $(date +%s) ))
    [ "$left" -ge 1 ] || break
    seg="$log.part"
    rc=0
    # (timeout: a sanitizer report that deadlocks under libFuzzer's alarm would otherwise never end)
    timeout -k 10 $(( left + 120 )) "$bin" -max_total_time="$left" -timeout=1 -detect_leaks=1 -rss_limit_mb=4096 -print_final_stats=1 \
      -artifact_prefix="$fuzz/artifacts/${t}-" "$corpus" "$fuzz/seeds/$t" >"$seg" 2>&1 || rc=$?
    cat "$seg" >>"$log"
    n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$seg" | grep -o '[0-9]*$' || true)
    execs=$(( execs + ${n:-0} ))
    [ "$rc" = 0 ] && break
    artifact=$(grep -o "Test unit written to .*" "$seg" | tail -1 | sed 's/^Test unit written to //')
    if grep -q 'ERROR: libFuzzer: timeout' "$seg" && [ -n "$artifact" ]; then
      slow=0
      for _ in 1 2 3; do
        # at the default priority (a niced run's own scheduling delays are what is being ruled out)
        timeout -k 5 60 nice -n $(( -$(nice) )) "$bin" -timeout=1 -runs=1 "$artifact" >/dev/null 2>&1 || slow=$((slow + 1))
      done
      if [ "$slow" -lt 3 ]; then
        spurious=$((spurious + 1)); mv "$artifact" "$artifact.unconfirmed"; continue
      fi
    fi
    result="FOUND (exit $rc; see $log)"; status=1
    grep -E 'ERROR|SUMMARY|Test unit written' "$seg" | head -6 >&2 || true
    break
  done
  rm -f "$log.part"
  [ "$scratch" = 1 ] && rm -rf "$corpus"
  rate=$(( execs / (seconds > 0 ? seconds : 1) ))
  last=$(grep -E '#[0-9]+.*cov: [0-9]+ ft: [0-9]+' "$log" | tail -1 || true)
  cov=$(echo "$last" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || true)
  ft=$(echo "$last" | grep -o 'ft: [0-9]*' | grep -o '[0-9]*' || true)
  corpus_n=$(echo "$last" | grep -o 'corp: [0-9]*' | grep -o '[0-9]*' || true)
  printf '%-12s execs %-9s exec/s %-6s cov %-6s ft %-6s corpus %-5s unconfirmed-timeouts %s  %s\n' "$t" "$execs" \
    "$rate" "${cov:-?}" "${ft:-?}" "${corpus_n:-?}" "$spurious" "$result"
done
exit $status
