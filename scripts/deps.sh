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

# The first archive URI for bookworm in the machine's apt sources (deb822 or one-line form).
apt_mirror() {
  local f uri
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -e "$f" ] || continue
    uri=$(awk 'BEGIN{RS="";FS="\n"} /Suites:[^\n]*bookworm( |$|\n)/ && /Types:[^\n]*deb( |$|\n)/ {
            for (i = 1; i <= NF; i++) if ($i ~ /^URIs:/) { sub(/^URIs:[ \t]*/, "", $i); split($i, u, " "); print u[1]; exit } }' "$f")
    [ -n "$uri" ] && { echo "$uri"; return; }
  done
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -e "$f" ] || continue
    uri=$(awk '$1 == "deb" && $3 == "bookworm" { print $2; exit }' "$f")
    [ -n "$uri" ] && { echo "$uri"; return; }
  done
  echo "no bookworm archive in /etc/apt/sources*" >&2
  return 1
}
