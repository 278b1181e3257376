#!/usr/bin/env bash
# Installs the Debian 12 packages handeye needs, only those missing (apt-get update once).
set -euo pipefail

packages=(build-essential cmake ninja-build pkg-config qt6-base-dev qt6-charts-dev qt6-svg-dev
  libqt6svg6-dev libqt6opengl6-dev libgl1-mesa-dev libopencv-dev libeigen3-dev libsqlite3-dev sqlite3 libgtest-dev
  libbenchmark-dev nlohmann-json3-dev graphviz xvfb xauth libonnx-dev libprotobuf-dev protobuf-compiler
  libvtk9-dev libqhull-dev libopenmpi-dev openmpi-bin libx11-dev libgl1-mesa-dri)

# Names some packages only provide (libqt6svg6-dev is provided by qt6-svg-dev).
provided=$(dpkg-query -W -f='${db:Status-Abbrev} ${Provides}\n' 2>/dev/null | awk '$1 == "ii" {$1=""; print}' |
  tr ',' '\n' | sed 's/([^)]*)//g; s/^ *//; s/ *$//' | sort -u)
missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] && continue
  grep -qxF "$p" <<<"$provided" && continue
  missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages are installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
sudo=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
