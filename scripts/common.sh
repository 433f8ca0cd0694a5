# Shared by run.sh and test.sh: repository root and the CMake generator.
CTRSENSE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if command -v ninja >/dev/null 2>&1; then
  CTRSENSE_GENERATOR=(-G Ninja)
else
  CTRSENSE_GENERATOR=()
fi
CTRSENSE_JOBS="${CTRSENSE_JOBS:-$(nproc)}"
