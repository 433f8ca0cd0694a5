#!/usr/bin/env bash
# The rig of issue 10 without hardware: builds (release, as run.sh), starts the fake ATI Net F/T
# on 127.0.0.1:49152 and the fake GRBL on a pseudo-terminal linked at /tmp/ctrsense-grbl, then
# ctrsense on resources/rigs/loopback.json; the fakes stop when ctrsense exits. Arguments go to
# ctrsense. Without a display it runs under xvfb-run and saves a screenshot, as run.sh does.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
bash "$CTRSENSE_ROOT/scripts/deps.sh"

build="$CTRSENSE_ROOT/build/release"
cmake -S "$CTRSENSE_ROOT" -B "$build" "${CTRSENSE_GENERATOR[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCTRSENSE_BUILD_TESTS=OFF -DCTRSENSE_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "$CTRSENSE_JOBS" --target ctrsense ctrsense-cli ctrsense_plugins \
  ctrsense-fake-netft ctrsense-fake-grbl

pids=()
cleanup() { ((${#pids[@]})) && kill "${pids[@]}" 2>/dev/null; wait 2>/dev/null || true; }
trap cleanup EXIT
"$build/bin/ctrsense-fake-netft" --port 49152 --rate 7000 &
pids+=($!)
"$build/bin/ctrsense-fake-grbl" --link /tmp/ctrsense-grbl &
pids+=($!)
for _ in $(seq 50); do [[ -e /tmp/ctrsense-grbl ]] && break; sleep 0.1; done

rig="$CTRSENSE_ROOT/resources/rigs/loopback.json"
app="$build/bin/ctrsense"
if [[ -n "${DISPLAY:-}" || -n "${WAYLAND_DISPLAY:-}" ]]; then
  "$app" --rig "$rig" "$@"
else
  shot="$build/ctrsense-loopback.png"
  echo "No display: running ctrsense under xvfb-run for a few seconds; screenshot -> $shot"
  xvfb-run -a -s "-screen 0 1600x1000x24" env QT_QPA_PLATFORM=xcb "$app" --rig "$rig" \
    --screenshot "$shot" "$@"
fi
