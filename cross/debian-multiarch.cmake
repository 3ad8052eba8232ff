# Shared by arm64.cmake and armhf.cmake: a cross toolchain on Debian multiarch for the triple
# PRIVAUCTION_CROSS_TRIPLE, its programs run by PRIVAUCTION_CROSS_QEMU.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${PRIVAUCTION_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${PRIVAUCTION_CROSS_TRIPLE}-g++)
# Find target libraries and CMake package configs in /usr/lib/<triple>, headers in /usr/include
# (shared by all architectures under multiarch), programs on the build machine.
set(CMAKE_LIBRARY_ARCHITECTURE ${PRIVAUCTION_CROSS_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
# pkg-config (the build machine's) must see only the target's .pc files; Debian ships no
# <triple>-pkg-config wrapper in bookworm's crossbuild-essential.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${PRIVAUCTION_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")
# ctest and gtest_discover_tests (DISCOVERY_MODE PRE_TEST) run the target's binaries here.
set(CMAKE_CROSSCOMPILING_EMULATOR ${PRIVAUCTION_CROSS_QEMU};-L;/usr/${PRIVAUCTION_CROSS_TRIPLE})
