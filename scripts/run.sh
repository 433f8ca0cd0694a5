#!/usr/bin/env bash
# Set-up command 1: install what is missing, build (release), and start ctrsense on its built-in
# default. Until the GUI lands this runs ctrsense-cli on the bundled two-tube example robot and
# prints the estimated shape (shape CSV, SI units). Extra arguments go to ctrsense-cli.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
bash "$CTRSENSE_ROOT/scripts/deps.sh"

build="$CTRSENSE_ROOT/build/release"
cmake -S "$CTRSENSE_ROOT" -B "$build" "${CTRSENSE_GENERATOR[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCTRSENSE_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" -j "$CTRSENSE_JOBS" --target ctrsense-cli

cli="$build/app/ctrsense-cli"
if (($# > 0)); then
  exec "$cli" "$@"
fi
robot="$CTRSENSE_ROOT/resources/robots/robot-paper-two-tube.json"
echo "ctrsense-cli estimate: paper two-tube robot, outer tube turned 90 deg and pulled back"
echo "20 mm, no external load, gravity off (shape CSV: s,x,y,z in m, then the joint frames):"
exec "$cli" estimate --robot "$robot" --config 0deg,-20mm,90deg,-20mm \
  --wrench 0,0,0,0,0,0 --no-gravity
