# Shared by scripts/*: install the Debian packages a build needs, only when some are missing.
# Usage: . scripts/deps.sh; ensure_packages pkg...
ensure_packages() {
  local missing=()
  local p
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  if [ "${#missing[@]}" -eq 0 ]; then
    return 0
  fi
  echo "installing: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${missing[@]}"
}

# What the core, the daemon, privauctionctl, the simulator and the tests need.
BUILD_PACKAGES=(build-essential cmake ninja-build pkgconf libgmp-dev libssl-dev
  nlohmann-json3-dev libboost-dev libspdlog-dev libgtest-dev libgmock-dev libbenchmark-dev python3 openssl
  libcli11-dev libtomlplusplus-dev libsystemd-dev ccache systemd)

# Cross compilers, the target's -dev libraries (Debian multiarch) and qemu for running the
# target's binaries, for ARCH (arm64 or armhf).
ensure_cross_packages() {
  local arch=$1
  if ! dpkg --print-foreign-architectures | grep -qx "$arch"; then
    local sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    $sudo dpkg --add-architecture "$arch"
    $sudo apt-get update -qq
  fi
  # libboost-dev and pkgconf as :ARCH too: dpkg-checkbuilddeps wants the host architecture's
  # (both are Multi-Arch: same; pkgconf:ARCH brings the <triple>-pkg-config that dh uses).
  local libs=(libgmp-dev libssl-dev libspdlog-dev libfmt-dev libgtest-dev libgmock-dev
    libsystemd-dev libbenchmark-dev libtomlplusplus-dev libboost-dev pkgconf)
  ensure_packages "crossbuild-essential-$arch" qemu-user-static "${libs[@]/%/:$arch}"
}
