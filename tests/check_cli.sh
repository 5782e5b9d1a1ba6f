#!/bin/sh
# `volcast check` end to end on this machine's OpenCL devices: it must exit 0 and print a PASS
# line for every device and no FAIL line. Without a device it fails where one is required
# (VOLCAST_REQUIRE_DEVICE=1 or CI=true, as .ci/run sets) and skips (exit 77) otherwise.
volcast="$1"
# (LeakSanitizer's options as tests/support/cli.h gives the CLI's other runs: without TLS
# scanning, whose walk crashed LSan's tracer at the CLI's exit in some memory layouts; they
# matter only in the sanitizer build)
if [ -z "${LSAN_OPTIONS:-}" ]; then
  LSAN_OPTIONS="use_tls=0:print_suppressions=0:suppressions=$(cd "$(dirname "$0")" && pwd)/lsan_cli.supp"
  export LSAN_OPTIONS
fi
out=$("$volcast" check 2>&1)
status=$?
printf '%s\n' "$out"
case "$out" in
  *"no OpenCL device found"*)
    if [ "${VOLCAST_REQUIRE_DEVICE:-}" = 1 ] || [ "${CI:-}" = true ]; then
      echo "check_cli: no OpenCL device found, and one is required"
      exit 1
    fi
    echo "check_cli: skipped: no OpenCL device found"
    exit 77
    ;;
esac
if [ "$status" -ne 0 ]; then
  echo "check_cli: volcast check exited with status $status"
  exit 1
fi
if ! printf '%s\n' "$out" | grep -q '^PASS '; then
  echo "check_cli: no device passed"
  exit 1
fi
if printf '%s\n' "$out" | grep -q '^FAIL '; then
  echo "check_cli: a device failed"
  exit 1
fi
echo "check_cli: passed"
