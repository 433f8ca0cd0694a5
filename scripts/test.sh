#!/usr/bin/env bash
# Set-up command 2: install what is missing, build everything, run every test (ctest); then build
# and run the sanitizer set again under AddressSanitizer + UndefinedBehaviorSanitizer, and run
# each libFuzzer target for a few seconds (tests/fuzz).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
bash "$CTRSENSE_ROOT/scripts/deps.sh"

# -g1 (line tables: stack traces keep file and line) instead of -g: full debug info costs a
# third of the compile time on the 2-core CI machine (tst_robot.cpp: 25 s -> 18 s of CPU) and
# nothing here reads local variables.
relflags=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG")
build="$CTRSENSE_ROOT/build/ci"
cmake -S "$CTRSENSE_ROOT" -B "$build" "${CTRSENSE_GENERATOR[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "${relflags[@]}" -DCTRSENSE_STRICT=ON
cmake --build "$build" -j "$CTRSENSE_JOBS"
(cd "$build" && ctest -j "$CTRSENSE_JOBS" --output-on-failure --timeout 600)

# Sanitizers: the sanitizer set of tests/CMakeLists.txt, every offscreen test (the core, the CLI
# run as a process, the estimator worker, devices, widgets, the main window); not the render
# tests, which run under Xvfb. The target asan_tests builds exactly what they need.
started=$SECONDS
asan="$CTRSENSE_ROOT/build/asan"
cmake -S "$CTRSENSE_ROOT" -B "$asan" "${CTRSENSE_GENERATOR[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "${relflags[@]}" -DCTRSENSE_STRICT=ON -DCTRSENSE_SANITIZER=address,undefined -DCTRSENSE_BUILD_BENCH=OFF
cmake --build "$asan" -j "$CTRSENSE_JOBS" --target asan_tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
# Qt's own leak that no ctrsense code owns (QtTest's watchdog thread, under load): the file says.
export LSAN_OPTIONS="suppressions=$CTRSENSE_ROOT/tests/lsan-qt.supp"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
asan_set="$(paste -sd'|' "$asan/tests/asan-tests.txt")"
(cd "$asan" && ctest -R "^(${asan_set})\$" -j "$CTRSENSE_JOBS" --output-on-failure --timeout 900)
echo "test: sanitizer build and tests: $((SECONDS - started)) s"

# Fuzzing (tests/fuzz/README.md): a clang build of ctr_core and the parsers with libFuzzer, ASan
# and UBSan (warnings are not errors there: clang warns differently from the GCC that CI builds
# with), then every saved regression input once and 15 s per target from its seed corpus.
started=$SECONDS
fuzz="$CTRSENSE_ROOT/build/fuzz"
CC=clang-14 CXX=clang++-14 cmake -S "$CTRSENSE_ROOT" -B "$fuzz" "${CTRSENSE_GENERATOR[@]}" \
  -DCTRSENSE_FUZZ=ON -DCTRSENSE_BUILD_TESTS=OFF -DCTRSENSE_BUILD_BENCH=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1"
cmake --build "$fuzz" -j "$CTRSENSE_JOBS" --target fuzz_targets
bash "$CTRSENSE_ROOT/tests/fuzz/smoke.sh" "$fuzz" "${CTRSENSE_FUZZ_SECONDS:-15}"
echo "test: fuzz build and smoke runs: $((SECONDS - started)) s"
