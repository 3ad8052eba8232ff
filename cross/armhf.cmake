# Cross build for 32-bit Raspberry Pi OS / Debian armhf (ARMv7: Pi 2, 3, 4 in 32-bit mode; not
# ARMv6 Pi 1 / Zero), on Debian multiarch:
#   dpkg --add-architecture armhf; apt-get install crossbuild-essential-armhf qemu-user-static
#   and the -dev packages as :armhf (scripts/deps.sh, ensure_cross_packages).
# 32-bit ARM has no unsigned __int128: the field uses its portable 128-bit path there.
set(PRIVAUCTION_CROSS_TRIPLE arm-linux-gnueabihf)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(PRIVAUCTION_CROSS_QEMU qemu-arm-static)
set(PRIVAUCTION_CROSS_DEB_ARCH armhf)
set(PRIVAUCTION_CROSS_LOADER ld-linux-armhf.so.3)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
