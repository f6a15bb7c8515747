# Sourced before running a POINTDRAPE_SANITIZE build (ctest in packaging/quickstart.sh, the fuzz
# runs in tests/fuzz/run_fuzzers.sh). libtorch, OpenCV, OpenMP and the system libraries are not
# instrumented; the suppressions name only their frames (lsan.supp, ubsan.supp).
_pd_san_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# detect_container_overflow=0: containers filled by uninstrumented code (libtorch) carry no
# annotations; detect_odr_violation=0: libraries built twice into one process are not ours to fix.
export ASAN_OPTIONS="detect_container_overflow=0:detect_odr_violation=0:halt_on_error=1:detect_leaks=1:print_suppressions=0${PD_EXTRA_ASAN_OPTIONS:+:$PD_EXTRA_ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$_pd_san_dir/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$_pd_san_dir/ubsan.supp"
# libgphoto2's USB port driver (usb1.so, dlopen'd when OpenCV's gphoto2 backend is probed as a
# video file is opened) leaks 1 byte per probe and is unloaded before LeakSanitizer reports, so its
# frames read "<unknown module>" and no suppression can name them. Preloaded, it stays mapped (a
# preloaded object is never unloaded): its frames then name it and lsan.supp suppresses them by that
# name only. Found next to the system's libgphoto2_port; nothing is preloaded where it is missing.
_pd_gp=$(ldconfig -p 2>/dev/null | awk '/libgphoto2_port\.so/ {print $NF; exit}')
if [ -n "$_pd_gp" ]; then
  for _pd_drv in "$(dirname "$(realpath "$_pd_gp")")"/libgphoto2_port/*/usb1.so; do
    [ -f "$_pd_drv" ] && export LD_PRELOAD="$_pd_drv${LD_PRELOAD:+:$LD_PRELOAD}" && break
  done
fi
unset _pd_san_dir _pd_gp _pd_drv
