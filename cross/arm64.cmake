# Cross build for Raspberry Pi OS / Debian arm64 (Pi 3, 4, 5, Zero 2 W), on Debian multiarch:
#   dpkg --add-architecture arm64; apt-get install crossbuild-essential-arm64 qemu-user-static
#   and the -dev packages as :arm64 (scripts/deps.sh, ensure_cross_packages).
# Target libraries live in /usr/lib/aarch64-linux-gnu; no sysroot is needed. ctest runs the
# target's binaries under qemu (CMAKE_CROSSCOMPILING_EMULATOR).
set(PRIVAUCTION_CROSS_TRIPLE aarch64-linux-gnu)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(PRIVAUCTION_CROSS_QEMU qemu-aarch64-static)
set(PRIVAUCTION_CROSS_DEB_ARCH arm64)
set(PRIVAUCTION_CROSS_LOADER ld-linux-aarch64.so.1)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
