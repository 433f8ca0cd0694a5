#!/usr/bin/env bash
# Set-up command 1: install what is missing, build (release), and start ctrsense on its built-in
# default: the simulated two-tube robot, no hardware needed. Arguments go to ctrsense
# (e.g. --robot FILE, --rate 8000, --benchmark 10). Without a display it runs under xvfb-run
# and saves a screenshot instead of opening a window.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
bash "$CTRSENSE_ROOT/scripts/deps.sh"

build="$CTRSENSE_ROOT/build/release"
cmake -S "$CTRSENSE_ROOT" -B "$build" "${CTRSENSE_GENERATOR[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCTRSENSE_BUILD_TESTS=OFF -DCTRSENSE_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "$CTRSENSE_JOBS" --target ctrsense ctrsense-cli ctrsense_plugins

app="$build/bin/ctrsense"
if [[ -n "${DISPLAY:-}" || -n "${WAYLAND_DISPLAY:-}" ]]; then
  exec "$app" --demo "$@"
fi
shot="$build/ctrsense-screenshot.png"
echo "No display: running ctrsense under xvfb-run for a few seconds; screenshot -> $shot"
exec xvfb-run -a -s "-screen 0 1600x1000x24" env QT_QPA_PLATFORM=xcb "$app" --demo \
  --screenshot "$shot" "$@"
