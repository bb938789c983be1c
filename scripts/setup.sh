#!/usr/bin/env bash
# Installs every Debian 12 package placerec needs to build, run and test.
# Idempotent and non-interactive; run as root (or through sudo).
# libcpp-httplib-dev: the web view's HTTP server (server/web_server.h);
# chromium and a font: the web view's browser test (tests/web/), headless.
# libpng-dev, libdeflate-dev: core/png_rows.h reads a large PNG a row at a
# time (libpng directly; OpenCV's reader holds the whole frame), the common
# 8-bit ones inflated by libdeflate (core/png_deflate.h).
# python3-h2: the HTTP/2 rapid-reset client of the abuse tests (tests/abuse/).
# nginx: the proxy in front that bounds connection abuse (docker/nginx/), run
# by the abuse tests on a port and prefix of their own (the package's own
# service, if the init system starts it, is not used), and in front of two
# maps' index servers by map_partition_test (docker/nginx/maps.conf.template).
# python3-yaml: deployment_manifests_test reads docker/compose.yaml and docker/k8s/.
#
#   bash scripts/setup.sh               # what the build, the tests and CI need
#   bash scripts/setup.sh --containers  # and podman to build and run docker/ (scripts/compose_test.sh)
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto
  libopencv-dev libopencv-contrib-dev libpng-dev libdeflate-dev
  libeigen3-dev libsuitesparse-dev
  libsqlite3-dev sqlite3
  libspdlog-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  prometheus-cpp-dev
  libcpp-httplib-dev
  chromium fonts-dejavu-core
  clang-14 libclang-rt-14-dev
  openssl python3 python3-skimage
  python3-h2 nginx python3-yaml
)
# Not for CI: the compose deployment run by hand (../shared/design/containers.md);
# the dnsname plugin lets podman's CNI networks resolve the service names.
if [ "${1:-}" = "--containers" ]; then
  packages+=(podman buildah mmdebstrap runc podman-compose golang-github-containernetworking-plugin-dnsname)
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get -o DPkg::Lock::Timeout=600 update
"${sudo_cmd[@]}" apt-get -o DPkg::Lock::Timeout=600 install -y --no-install-recommends "${missing[@]}"
