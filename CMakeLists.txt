cmake_minimum_required(VERSION 3.25)
project(privauctiond VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(PRIVAUCTION_BUILD_TESTS "Build the test suite" ON)
option(PRIVAUCTION_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(PRIVAUCTION_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PRIVAUCTION_TSAN "Build with ThreadSanitizer (not with PRIVAUCTION_SANITIZE)" OFF)
option(PRIVAUCTION_WERROR "Treat warnings as errors" OFF)
# u128/i128 (core/include/privauction/uint128.h) are the native __int128 types where the compiler
# has them; armhf has none and always uses the portable classes. ON forces the classes everywhere,
# so the portable path is built and tested on amd64. Global: every translation unit must agree.
option(PRIVAUCTION_PORTABLE_INT128 "Use the portable 128-bit integer classes even with __int128" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(PRIVAUCTION_WERROR)
  add_compile_options(-Werror)
endif()
# 32-bit ARM: GCC notes that the passing of some aggregates changed in GCC 7.1 (-Wpsabi), a few
# hundred times per build. Everything we link on bookworm is built by GCC 12, so the note is noise.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  add_compile_options(-Wno-psabi)
endif()
if(PRIVAUCTION_PORTABLE_INT128)
  add_compile_definitions(PRIVAUCTION_PORTABLE_INT128=1)
endif()
if(PRIVAUCTION_SANITIZE)
  # Sanitizer builds run every assert, whatever the build type: no NDEBUG.
  foreach(config RELEASE RELWITHDEBINFO MINSIZEREL)
    string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_${config} "${CMAKE_CXX_FLAGS_${config}}")
  endforeach()
  add_compile_definitions(PRIVAUCTION_SANITIZE_BUILD=1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(PRIVAUCTION_TSAN)
  if(PRIVAUCTION_SANITIZE)
    message(FATAL_ERROR "PRIVAUCTION_TSAN and PRIVAUCTION_SANITIZE cannot be combined")
  endif()
  # Boost.Asio's handler fences (atomic_thread_fence) are outside what TSan models (-Wtsan);
  # its handoffs between threads go through the scheduler's mutex, which TSan does see.
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -Wno-tsan)
  add_link_options(-fsanitize=thread)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(GMP REQUIRED IMPORTED_TARGET gmp)
find_package(OpenSSL 3.0 REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(spdlog 1.10 REQUIRED)

add_subdirectory(core)
add_subdirectory(daemon)
add_subdirectory(client)
add_subdirectory(testkit)
add_subdirectory(tools)

if(PRIVAUCTION_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PRIVAUCTION_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
