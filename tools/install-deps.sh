#!/usr/bin/env bash
# Installs every Debian 12 package sarad needs to build, test and run.
# Idempotent: packages already present are skipped; prints what it installs.
set -euo pipefail

packages=(
  build-essential cmake ccache pkg-config git
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libtomlplusplus-dev libfmt-dev libspdlog-dev
  libtorch-dev libopenblas0-pthread
  libxgboost-dev xgboost liblinear-dev
  libhnswlib-dev libsqlite3-dev libcpp-httplib-dev libssl-dev
  libeigen3-dev gnuplot-nox libpng-dev libgif-dev ffmpeg chromium fonts-dejavu-core
  # the docs site (make docs): MkDocs with the Material theme and the Python API reference
  mkdocs mkdocs-material mkdocstrings mkdocstrings-python-handlers
  # the Python package (pybind11), its tests and `pip install .`; highway-env and
  # Stable-Baselines3 need pandas, pygame, matplotlib, cloudpickle, torch, tqdm, rich
  pybind11-dev python3-dev python3-numpy python3-pytest python3-pip python3-setuptools python3-wheel
  python3-venv python3-torch python3-pandas python3-pygame python3-matplotlib python3-cloudpickle
  python3-typing-extensions python3-tqdm python3-rich
  # the Slurm backend's tests run a single-node cluster (tools/slurm-local.sh)
  slurm-wlm munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
