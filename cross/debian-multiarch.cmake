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
# qemu runs them against the multiarch root, "-L /" (no prefix): the dynamic loader is then
# /lib/<loader> from libc6:<arch>, the same package as the libc.so.6 it loads from
# /lib/<triple>. Never "-L /usr/<triple>": that picks the cross toolchain's loader
# (libc6-<arch>-cross, glibc 2.36-8cross1 in bookworm) while the loader still finds the
# libraries, libc.so.6 included, of libc6:<arch> (2.36-9+deb12uN) in /lib/<triple>. The loader
# and libc share private data (GLIBC_PRIVATE: the thread list, static TLS), so the mix breaks
# pthread_create: SIGSEGV on armhf, a spin on arm64, in any program that starts a thread.
if(NOT EXISTS /lib/${PRIVAUCTION_CROSS_LOADER})
  message(FATAL_ERROR "/lib/${PRIVAUCTION_CROSS_LOADER} is missing: install libc6:${PRIVAUCTION_CROSS_DEB_ARCH} "
                      "(scripts/deps.sh, ensure_cross_packages) to run the tests under qemu")
endif()
set(CMAKE_CROSSCOMPILING_EMULATOR ${PRIVAUCTION_CROSS_QEMU};-L;/)
