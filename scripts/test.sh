#!/usr/bin/env bash
# Set-up command 2: install what is missing, build everything, run every test (ctest), then build
# and run the core tests again under AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
bash "$CTRSENSE_ROOT/scripts/deps.sh"

build="$CTRSENSE_ROOT/build/ci"
cmake -S "$CTRSENSE_ROOT" -B "$build" "${CTRSENSE_GENERATOR[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCTRSENSE_STRICT=ON
cmake --build "$build" -j "$CTRSENSE_JOBS"
(cd "$build" && ctest -j "$CTRSENSE_JOBS" --output-on-failure --timeout 600)

# Sanitizers: the core tests only (the labels mirror the folders; see tests/CMakeLists.txt).
asan="$CTRSENSE_ROOT/build/asan"
cmake -S "$CTRSENSE_ROOT" -B "$asan" "${CTRSENSE_GENERATOR[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCTRSENSE_STRICT=ON -DCTRSENSE_SANITIZER=address,undefined -DCTRSENSE_BUILD_BENCH=OFF
cmake --build "$asan" -j "$CTRSENSE_JOBS" --target core_tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
(cd "$asan" && ctest -L core -j "$CTRSENSE_JOBS" --output-on-failure --timeout 900)
