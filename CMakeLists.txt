# Tessera: distributed particle-based volume rendering for tiled display walls.
cmake_minimum_required(VERSION 3.20)
project(Tessera LANGUAGES CXX VERSION 0.1)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TESSERA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TESSERA_FUZZ "Build the libFuzzer targets in tests/fuzz (clang, with TESSERA_SANITIZE)" OFF)
option(TESSERA_BUILD_TESTS "Build the test suite" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(MPI REQUIRED COMPONENTS CXX)
find_package(SDL2 REQUIRED)
find_package(SDL2_ttf REQUIRED)
find_package(glm REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Warnings applied to every target of ours (pbrt's pbrt_warnings).
add_library(tessera_warnings INTERFACE)
target_compile_options(tessera_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                  -Wno-sign-conversion -Wnon-virtual-dtor)
if(TESSERA_SANITIZE)
  # Every finding aborts (UBSan would otherwise print and go on, and the test would pass).
  target_compile_options(tessera_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all
                                                    -fno-omit-frame-pointer)
  target_link_options(tessera_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all)
  # Tests that measure resident memory read this: ASan's shadow memory and quarantine change the figures.
  target_compile_definitions(tessera_warnings INTERFACE TESSERA_SANITIZED=1)
endif()
if(TESSERA_FUZZ)
  # Coverage instrumentation of all our code, for the fuzz targets (tests/fuzz/) to steer by.
  target_compile_options(tessera_warnings INTERFACE -fsanitize=fuzzer-no-link)
endif()

add_subdirectory(common)
add_subdirectory(wallconfig)
add_subdirectory(compute)
add_subdirectory(display)

if(TESSERA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
