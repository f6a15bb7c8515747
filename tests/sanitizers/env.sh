# Sourced before running a POINTDRAPE_SANITIZE build (ctest in packaging/quickstart.sh, the fuzz
# runs in tests/fuzz/run_fuzzers.sh). libtorch, OpenCV, OpenMP and the system libraries are not
# instrumented; the suppressions name only their frames (lsan.supp, ubsan.supp).
_pd_san_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# detect_container_overflow=0: containers filled by uninstrumented code (libtorch) carry no
# annotations; detect_odr_violation=0: libraries built twice into one process are not ours to fix.
export ASAN_OPTIONS="detect_container_overflow=0:detect_odr_violation=0:halt_on_error=1:detect_leaks=1:print_suppressions=0${PD_EXTRA_ASAN_OPTIONS:+:$PD_EXTRA_ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$_pd_san_dir/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$_pd_san_dir/ubsan.supp"
# Drivers that libraries dlopen and unload again before LeakSanitizer's report at exit: what they
# allocated then reads as leaked (reachable only from their unmapped globals) from an "<unknown
# module>" that no suppression can name. Preloaded, a driver is never unloaded (dlclose keeps a
# preloaded object), so its memory stays reachable or its frames keep their name. Each is found next
# to the system library that loads it; nothing is preloaded where it is missing.
# - Mesa's DRI driver (dri/swrast_dri.so, loaded by libGLX_mesa / libEGL_mesa for the GUI under
#   xvfb or EGL): 112 bytes held by its globals were reported at every GUI process's exit (the
#   `pointdrape --screenshot` child of tests/ui failed on it); preloaded, nothing is reported.
# - libgphoto2's USB port driver (libgphoto2_port/<version>/usb1.so, loaded when OpenCV probes its
#   gphoto2 backend at each video file it opens): it leaks 1 byte a probe of its own (2.5 KB in
#   tests/core/fit); preloaded, its frames name it and lsan.supp suppresses them by that name.
_pd_lib_dir() {  # the folder of the system library $1 (ldconfig's cache), "" when absent
  local l
  l=$(ldconfig -p 2>/dev/null | awk -v n="$1" '$1 == n {print $NF; exit}')
  [ -n "$l" ] && dirname "$(realpath "$l")"
}
for _pd_drv in "$(_pd_lib_dir libGLX_mesa.so.0)/dri/swrast_dri.so" \
               "$(_pd_lib_dir libgphoto2_port.so.12)"/libgphoto2_port/*/usb1.so; do
  case "$_pd_drv" in /*) [ -f "$_pd_drv" ] && export LD_PRELOAD="$_pd_drv${LD_PRELOAD:+:$LD_PRELOAD}" ;; esac
done
unset -f _pd_lib_dir
unset _pd_san_dir _pd_drv
