#!/usr/bin/env bash
# Installs the Debian 12 packages ctrsense needs, only those that are missing.
# Uses apt-get as root, or through sudo when not root. Sourced or run by run.sh and test.sh.
set -euo pipefail

CTRSENSE_PACKAGES=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev          # core: linear algebra and geometry
  nlohmann-json3-dev     # core: robot files without Qt (header-only)
  qt6-base-dev           # Qt Core/Gui/Widgets/Test: the GUI, plugins, settings, tests
  libqt6opengl6-dev      # QOpenGLWidget, which hosts the VTK view
  qt6-serialport-dev     # devices/grbl: the GRBL drive's serial port (QSerialPort)
  libvtk9-dev            # the 3D view (plain VTK; never libvtk9-qt-dev, it is built for Qt 5)
  libgl-dev              # OpenGL headers for the VTK window
  xvfb xauth             # tests that render pixels run under xvfb-run
  libgl1-mesa-dri libglx-mesa0  # software OpenGL (llvmpipe) for Xvfb
  libbenchmark-dev       # bench/: Google Benchmark
  fonts-dejavu-core      # text in the PNG charts (Qt offscreen painting)
  # issue 12, plot export: the wrench plots as SVG (QSvgGenerator, vector), beside PNG
  qt6-svg-dev
  # tests/fuzz: libFuzzer targets (clang++ -fsanitize=fuzzer,address,undefined). The sanitizer
  # and libFuzzer runtime is only a recommendation (of libclang-common-14-dev), and apt-get runs
  # with --no-install-recommends below: it must be named.
  clang-14 libclang-rt-14-dev
  # Issue 12, install: cpack -G DEB finds the package's dependencies with dpkg-shlibdeps
  # (dpkg-dev) in the ELF files that file(1) picks out; tst_install validates the desktop entry.
  dpkg-dev file desktop-file-utils
  # ui/export video (issue 12): OpenCV's VideoWriter/VideoCapture (FFmpeg: MJPG, H.264) and the
  # BGR conversion. The per-module packages only: libopencv-dev would pull highgui (Qt 5) and viz.
  libopencv-core-dev libopencv-imgproc-dev libopencv-videoio-dev
  # issue 12, PDF report: tst_report reads the PDF back (pdfinfo: page count; pdftotext: text)
  poppler-utils
)

missing=()
for p in "${CTRSENSE_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "deps: all ${#CTRSENSE_PACKAGES[@]} packages present"
  exit 0
fi

echo "deps: installing ${missing[*]}"
if [[ $(id -u) -eq 0 ]]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "deps: missing packages (${missing[*]}) and neither root nor sudo to install them" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -qq
"${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
