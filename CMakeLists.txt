cmake_minimum_required(VERSION 3.25)
# The one place the version is written: include/alcal/version.hpp and `alcal --version`
# are generated from it.
project(alcal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)  # for tools/tidy (clang-tidy)
# Rebuilds of other trees of the same sources (worktrees, CI's clone) come from the cache.
find_program(ALCAL_CCACHE ccache)
if(ALCAL_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${ALCAL_CCACHE})
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ALCAL_OPENMP "Parallel selectors and batched kernels with OpenMP" ON)
option(ALCAL_NATIVE "Compile everything for this machine's instruction set (-march=native): not portable; the default build carries per-ISA kernels instead" OFF)
option(ALCAL_BUILD_IO "Build the file layer alcal_io (CSV, robot TOML and URDF, grids; needs toml++, urdfdom)" ON)
option(ALCAL_BUILD_CLI "Build the alcal command-line tool (CLI11, fmt, toml++)" ON)
option(ALCAL_BUILD_TESTS "Build the doctest suite" ON)
option(ALCAL_BUILD_BENCH "Build the Google Benchmark runner" ON)
option(ALCAL_NLOPT "Build the NLopt DIRECT backend (reference and optional optimizer)" ON)
option(ALCAL_BENCH_TORCH "Add LibTorch peers to the benchmarks" OFF)
option(ALCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ALCAL_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(ALCAL_WERROR "Treat warnings in alcal's own code as errors (CI turns it on)" OFF)
option(ALCAL_PYTHON "Build the Python module alcal (pybind11, NumPy)" OFF)
option(ALCAL_URDF "URDF robots in alcal_io (urdfdom, tinyxml2); OFF where the target has no urdfdom" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(ALCAL_OPENMP)
  find_package(OpenMP REQUIRED)
endif()

include(cmake/AlcalTargets.cmake)

if(ALCAL_SANITIZE OR ALCAL_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(ALCAL_SANITIZED=1)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # One ASan runtime for every program, the shared one (as GCC links it): the Python
    # suite preloads it into the interpreter, and the CLI runs it starts inherit that.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-runtime-dir OUTPUT_VARIABLE ALCAL_CLANG_RUNTIME_DIR
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    add_link_options(-shared-libasan -Wl,-rpath,${ALCAL_CLANG_RUNTIME_DIR})
  endif()
endif()
if(ALCAL_NATIVE)
  add_compile_options(-march=native)
endif()
# The network's kernels for each x86-64 instruction set, chosen at run time (core/isa.hpp):
# the rest of the build targets the baseline, so one binary runs on any x86-64 machine.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(ALCAL_X86_KERNELS ON)
else()
  set(ALCAL_X86_KERNELS OFF)
endif()

# The commit the build was configured at, for reports ("unknown" outside a git checkout).
execute_process(COMMAND git rev-parse --short=10 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE ALCAL_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT ALCAL_GIT_COMMIT)
  set(ALCAL_GIT_COMMIT unknown)
endif()
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/alcal/version.hpp @ONLY)

# --- The library, one target per area, linked as the dependency graph below. A header
# or source of an area may include only its own area's headers and those of the areas
# it depends on (transitively); the alcal_layers step fails the build otherwise.
# Only Eigen is needed (OpenMP optional) up to calib and export; io adds toml++ and urdfdom.
alcal_area(core)
alcal_area(data DEPS core)
alcal_area(kinematics DEPS core)
alcal_area(nn DEPS core FMA)
if(ALCAL_X86_KERNELS)
  alcal_isa_kernels(nn avx512 -mavx512f -mavx512dq -mavx2 -mfma)
  alcal_isa_kernels(nn avx2 -mavx2 -mfma)
endif()
# Adam's update runs with FMA in the AVX2 and AVX-512 variants (core/isa_loops.hpp): without
# contraction its bits do not depend on which multiply-add a compiler chooses to fuse.
set_source_files_properties(src/nn/adam.cpp TARGET_DIRECTORY alcal_nn PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
alcal_area(opt DEPS core EXCLUDE nlopt_direct.cpp)
alcal_area(model DEPS nn data kinematics)
alcal_area(measure DEPS kinematics)
alcal_area(select DEPS model opt measure)
alcal_area(calib DEPS select measure)
alcal_area(export DEPS model)

# --- io: files (CSV, robot TOML and URDF, experiment grids), atomic writes.
# Without it (ALCAL_BUILD_IO=OFF) only the areas above are built: all a controller needs.
if(NOT ALCAL_BUILD_IO AND (ALCAL_BUILD_CLI OR ALCAL_BUILD_TESTS OR ALCAL_BUILD_BENCH OR ALCAL_FUZZ OR ALCAL_PYTHON))
  message(FATAL_ERROR "ALCAL_BUILD_IO=OFF builds the core library only: also set ALCAL_BUILD_CLI, "
                      "ALCAL_BUILD_TESTS, ALCAL_BUILD_BENCH and ALCAL_PYTHON to OFF")
endif()
if(ALCAL_BUILD_IO)
  if(CMAKE_CROSSCOMPILING)
    # Debian's toml++ package holds a library for the build machine only; its headers
    # work header-only, which is how a cross build uses them. A directory holding just
    # them keeps the build machine's /usr/include off the cross compiler's path.
    find_path(ALCAL_TOMLPP_DIR toml++/toml.h REQUIRED)
    file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/host-headers)
    file(CREATE_LINK ${ALCAL_TOMLPP_DIR}/toml++ ${PROJECT_BINARY_DIR}/host-headers/toml++ SYMBOLIC)
    add_library(alcal_tomlplusplus INTERFACE)
    target_include_directories(alcal_tomlplusplus SYSTEM INTERFACE ${PROJECT_BINARY_DIR}/host-headers)
    target_compile_definitions(alcal_tomlplusplus INTERFACE TOML_HEADER_ONLY=1)
    add_library(tomlplusplus::tomlplusplus ALIAS alcal_tomlplusplus)
  else()
    find_package(tomlplusplus 3 REQUIRED)
  endif()
  file(READ ${PROJECT_SOURCE_DIR}/data/icub_right_arm.toml ALCAL_EMBEDDED_ROBOT)
  configure_file(src/io/embedded_robot.cpp.in ${PROJECT_BINARY_DIR}/embedded_robot.cpp @ONLY)
  # Without URDF support (ALCAL_URDF=OFF), URDF robots are an error naming the file.
  if(ALCAL_URDF)
    set(ALCAL_IO_EXCLUDE urdf_unavailable.cpp)
  else()
    set(ALCAL_IO_EXCLUDE urdf_robot.cpp)
  endif()
  alcal_area(io DEPS calib EXTRA_SOURCES ${PROJECT_BINARY_DIR}/embedded_robot.cpp EXCLUDE ${ALCAL_IO_EXCLUDE})
  target_link_libraries(alcal_io PRIVATE tomlplusplus::tomlplusplus)
  if(ALCAL_URDF)
    # URDF robots: urdfdom builds the model (console_bridge carries its messages), tinyxml2
    # gives line numbers for errors and rewrites joint origins in the calibrated file.
    find_package(urdfdom REQUIRED)
    find_package(tinyxml2 REQUIRED)
    target_link_libraries(alcal_io PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 ${console_bridge_LIBRARIES})
    target_include_directories(alcal_io SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
    target_compile_definitions(alcal_io PUBLIC ALCAL_HAVE_URDF=1)
  endif()
endif()

# NLopt's DIRECT behind our optimizer interface (its header is opt/nlopt_direct.hpp).
if(ALCAL_NLOPT)
  find_package(NLopt 2.7 REQUIRED)
  alcal_area(nlopt AREA opt DEPS opt SOURCES src/opt/nlopt_direct.cpp)
  target_link_libraries(alcal_nlopt PRIVATE NLopt::nlopt)
  target_compile_definitions(alcal_nlopt PUBLIC ALCAL_HAVE_NLOPT=1)
endif()

# --- experiment: running grids into directories (shards, resume, claims) and merging
# them; the DIRECT backends by name (NLopt's when built with it).
if(ALCAL_BUILD_IO)
  alcal_area(experiment DEPS io)
  if(ALCAL_NLOPT)
    target_link_libraries(alcal_experiment PUBLIC alcal_nlopt)
  endif()
endif()

alcal_layers_check()

# --- the CLI
if(ALCAL_BUILD_CLI)
  find_package(CLI11 REQUIRED)
  find_package(fmt REQUIRED)
  file(GLOB ALCAL_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
  add_executable(alcal ${ALCAL_CLI_SOURCES})
  target_link_libraries(alcal PRIVATE alcal_experiment alcal_export CLI11::CLI11 fmt::fmt)
  if(ALCAL_NLOPT)
    target_link_libraries(alcal PRIVATE alcal_nlopt)
  endif()
  alcal_eigen_settings(alcal)
  alcal_warnings(alcal)
endif()

if(ALCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ALCAL_PYTHON)
  add_subdirectory(python)
endif()
if(ALCAL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# --- fuzz targets (clang): cmake --preset asan (tools/fuzz). The coverage that guides
# libFuzzer is compiled into the areas that parse files (io, and model for .alm files)
# only: everywhere it would slow the whole suite of that tree by half.
if(ALCAL_FUZZ)
  target_compile_options(alcal_io PRIVATE -fsanitize=fuzzer-no-link)
  target_compile_options(alcal_model PRIVATE -fsanitize=fuzzer-no-link)
  foreach(target csv robot grid model scenario cell)
    add_executable(fuzz_${target} tests/fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE alcal_io)
    target_include_directories(fuzz_${target} PRIVATE tests/fuzz)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    # libFuzzer's static library puts libstdc++ first among the shared ones, where the
    # shared ASan runtime must come first: the fuzzers (never run from Python) link it statically.
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer -static-libsan)
  endforeach()
endif()

# A cross build's toml++ is a header-only stand-in, not a package to export.
if(NOT CMAKE_CROSSCOMPILING)
  include(cmake/AlcalInstall.cmake)
endif()
