#!/usr/bin/env bash
# Installs the Debian 12 packages natlab builds and runs with, when they are missing.
# As root it runs apt-get non-interactively; otherwise it prints the exact command and stops.
set -euo pipefail

packages=(
  cmake make g++ pkg-config
  libtorch-dev                                  # the VAE (generator/)
  libsdl2-dev libsdl2-ttf-dev fonts-dejavu-core # the study app (experiment/)
  libgl-dev libegl-dev libegl-mesa0 libgles-dev libgl1-mesa-dri  # OpenGL, headless EGL
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev   # H.264 video
  libboost-math-dev                             # F distribution, quadrature (analysis/)
  libcairo2-dev                                 # figures
  libeigen3-dev libnlopt-dev                    # the linear mixed model (Eigen, BOBYQA as lme4)
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libzip-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  r-base-core                                   # reference values for the statistics tests
  xvfb                                          # optional X server for app tests
  clang-format                                  # make check-format (CI): the .clang-format style
  chromium nodejs python3                       # the online study's tests: headless browser, its schedule in JS
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "natlab needs these Debian packages; install them with:" >&2
  echo "  sudo apt-get install -y --no-install-recommends ${missing[*]}" >&2
  exit 1
fi

echo "installing missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${missing[@]}"
