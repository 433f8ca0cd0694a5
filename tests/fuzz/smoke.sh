#!/usr/bin/env bash
# Smoke run of the libFuzzer targets (scripts/test.sh calls it after building them):
#   tests/fuzz/smoke.sh BUILD_DIR [SECONDS] [TARGET...]
# For each target: every saved input of regressions/<name>/ once (the bugs fuzzing found stay
# fixed), then SECONDS (default 15) of fuzzing from a copy of corpus/<name>/ in a temporary
# directory (the repository is never written). Any crash, leak, uncaught exception, failed
# property, input slower than 10 s or RSS over 2 GiB fails the run; the input is kept in
# BUILD_DIR/fuzz-artifacts/ and printed as hex on stderr.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build="${1:?usage: smoke.sh BUILD_DIR [SECONDS] [TARGET...]}"
seconds="${2:-15}"
shift $(( $# >= 2 ? 2 : 1 ))
targets=("$@")
if ((${#targets[@]} == 0)); then
  # Every target whose executable was built (fuzz_settings needs Qt6::Core; it is the last).
  for dir in "$here"/corpus/*/; do
    name="$(basename "$dir")"
    [[ -x "$build/tests/fuzz/fuzz_$name" ]] && targets+=("$name")
  done
fi

artifacts="$build/fuzz-artifacts"
mkdir -p "$artifacts"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# Leaks count as failures; UBSan stops at the first finding (the code is built with
# -fno-sanitize-recover=all too).
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
flags=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -print_final_stats=1)

failed=()
report() {  # name, log, what
  echo "fuzz: $1: $3 (log: $2)" >&2
  tail -n 40 "$2" >&2
  for f in "$artifacts/$1"-*; do
    [[ -f "$f" ]] || continue
    echo "fuzz: $1: input $f:" >&2
    head -c 2048 "$f" | od -An -tx1 -v >&2
  done
  failed+=("$1")
}

# Per-target flags. settings: Qt keeps every settings file it parsed in a cache, so nearly every
# input allocates more than it frees and libFuzzer would run a full leak scan after each one
# (10 times slower); leaks are still checked when the run ends (ASAN_OPTIONS detect_leaks=1).
target_flags() {
  case "$1" in
    settings) echo -detect_leaks=0 ;;
  esac
}

for name in "${targets[@]}"; do
  exe="$build/tests/fuzz/fuzz_$name"
  read -ra extra <<<"$(target_flags "$name")"
  rm -f "$artifacts/$name"-*
  start=$SECONDS
  if [[ -d "$here/regressions/$name" ]] && compgen -G "$here/regressions/$name/*" >/dev/null; then
    log="$work/$name-regressions.log"
    if ! "$exe" "${flags[@]}" "${extra[@]}" -artifact_prefix="$artifacts/$name-" \
        "$here"/regressions/"$name"/* >"$log" 2>&1; then
      report "$name" "$log" "a saved regression input fails again"
      continue
    fi
  fi
  cp -r "$here/corpus/$name" "$work/corpus-$name"
  log="$work/$name.log"
  if "$exe" "${flags[@]}" "${extra[@]}" -max_total_time="$seconds" -artifact_prefix="$artifacts/$name-" \
      "$work/corpus-$name" >"$log" 2>&1; then
    runs="$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -Eo '[0-9]+$' || true)"
    echo "fuzz: $name: ${runs:-?} runs in $((SECONDS - start)) s, no finding"
  else
    report "$name" "$log" "finding"
  fi
done

if ((${#failed[@]})); then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
