# Sourced before running a POINTDRAPE_SANITIZE build (ctest in packaging/quickstart.sh, the fuzz
# runs in tests/fuzz/run_fuzzers.sh). libtorch, OpenCV, OpenMP and the system libraries are not
# instrumented; the suppressions name only their frames (lsan.supp, ubsan.supp).
_pd_san_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# detect_container_overflow=0: containers filled by uninstrumented code (libtorch) carry no
# annotations; detect_odr_violation=0: libraries built twice into one process are not ours to fix.
export ASAN_OPTIONS="detect_container_overflow=0:detect_odr_violation=0:halt_on_error=1:detect_leaks=1:print_suppressions=0${PD_EXTRA_ASAN_OPTIONS:+:$PD_EXTRA_ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$_pd_san_dir/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$_pd_san_dir/ubsan.supp"
unset _pd_san_dir
