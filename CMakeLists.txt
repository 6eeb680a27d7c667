cmake_minimum_required(VERSION 3.25)
project(alcal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ALCAL_OPENMP "Parallel selectors and batched kernels with OpenMP" ON)
option(ALCAL_NATIVE "Compile for this machine's instruction set (-march=native)" ON)
option(ALCAL_BUILD_IO "Build the file layer alcal_io (CSV, robot TOML, grids; needs toml++)" ON)
option(ALCAL_BUILD_CLI "Build the alcal command-line tool (CLI11, fmt, toml++)" ON)
option(ALCAL_BUILD_TESTS "Build the doctest suite" ON)
option(ALCAL_BUILD_BENCH "Build the Google Benchmark runner" ON)
option(ALCAL_NLOPT "Build the NLopt DIRECT backend (reference and optional optimizer)" ON)
option(ALCAL_BENCH_TORCH "Add LibTorch peers to the benchmarks" OFF)
option(ALCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ALCAL_PYTHON "Build the Python module alcal (pybind11, NumPy)" OFF)
if(ALCAL_PYTHON)
  # The static libraries end up inside a shared Python extension.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(ALCAL_OPENMP)
  find_package(OpenMP REQUIRED)
endif()

# Warnings for our own targets only.
function(alcal_warnings target)
  target_compile_options(${target} PRIVATE $<BUILD_INTERFACE:-Wall -Wextra -Wpedantic>)
  # GCC 12 reports false positives inside Eigen's inlined AVX-512 kernels (partial
  # packets of 7-vectors); they point into system headers, not at our code.
  if(NOT ALCAL_OPENMP)  # the OpenMP pragmas are meant to be ignored then
    target_compile_options(${target} PRIVATE -Wno-unknown-pragmas)
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized -Wno-uninitialized -Wno-restrict)
  endif()
endfunction()

option(ALCAL_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(ALCAL_SANITIZE OR ALCAL_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(ALCAL_SANITIZED=1)
endif()
if(ALCAL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(ALCAL_NATIVE)
  add_compile_options(-march=native)
endif()

# --- alcal_core: kinematics, nn, select, opt, calib. Needs only Eigen (OpenMP optional).
file(GLOB ALCAL_CORE_SOURCES CONFIGURE_DEPENDS
  src/core/*.cpp src/kinematics/*.cpp src/nn/*.cpp src/select/*.cpp src/opt/*.cpp src/calib/*.cpp src/export/*.cpp)
add_library(alcal_core ${ALCAL_CORE_SOURCES})
add_library(alcal::core ALIAS alcal_core)
target_include_directories(alcal_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(alcal_core PUBLIC Eigen3::Eigen)
# No hidden threads: Eigen must not parallelize its products behind our back (our own
# OpenMP loops decide), and the GEMM packing buffers of our layer sizes go on the stack
# so that predict() allocates nothing.
target_compile_definitions(alcal_core PUBLIC EIGEN_DONT_PARALLELIZE EIGEN_STACK_ALLOCATION_LIMIT=1048576)
if(ALCAL_OPENMP)
  target_link_libraries(alcal_core PUBLIC OpenMP::OpenMP_CXX)
  target_compile_definitions(alcal_core PUBLIC ALCAL_HAVE_OPENMP=1)
endif()
# -fno-math-errno lets GCC vectorize sqrt in plain loops (Adam); nothing of ours reads
# errno from math. -ffp-contract=off: no silent FMA contraction, so scalar arithmetic
# (DIRECT's hull tests, the bookkeeping of every selector) rounds the same on every
# machine and as in the reference implementations.
target_compile_options(alcal_core PRIVATE -fno-math-errno -ffp-contract=off)
alcal_warnings(alcal_core)

# --- alcal_io: files (CSV, robot TOML, experiment grids), atomic writes. toml++.
# Without it (ALCAL_BUILD_IO=OFF) only alcal_core is built: all a controller needs.
if(NOT ALCAL_BUILD_IO AND (ALCAL_BUILD_CLI OR ALCAL_BUILD_TESTS OR ALCAL_BUILD_BENCH OR ALCAL_FUZZ))
  message(FATAL_ERROR "ALCAL_BUILD_IO=OFF builds the core library only: also set ALCAL_BUILD_CLI, "
                      "ALCAL_BUILD_TESTS and ALCAL_BUILD_BENCH to OFF")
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
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/icub_right_arm.toml ALCAL_EMBEDDED_ROBOT)
  configure_file(src/io/embedded_robot.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_robot.cpp @ONLY)
  file(GLOB ALCAL_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
  add_library(alcal_io ${ALCAL_IO_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/embedded_robot.cpp)
  add_library(alcal::io ALIAS alcal_io)
  target_link_libraries(alcal_io PUBLIC alcal_core PRIVATE tomlplusplus::tomlplusplus)
  # Cell files record the version that wrote them (include/alcal/io/cell_file.hpp).
  target_compile_definitions(alcal_io PRIVATE ALCAL_VERSION_STRING="${PROJECT_VERSION}")
  # URDF robots: urdfdom builds the model (console_bridge carries its messages), tinyxml2
  # gives line numbers for errors and rewrites joint origins in the calibrated file.
  find_package(urdfdom REQUIRED)
  find_package(tinyxml2 REQUIRED)
  target_link_libraries(alcal_io PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 ${console_bridge_LIBRARIES})
  target_include_directories(alcal_io SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
  alcal_warnings(alcal_io)
endif()

# --- alcal_nlopt: NLopt's DIRECT behind our optimizer interface.
if(ALCAL_NLOPT)
  find_package(NLopt 2.7 REQUIRED)
  file(GLOB ALCAL_NLOPT_SOURCES CONFIGURE_DEPENDS src/opt_nlopt/*.cpp)
  add_library(alcal_nlopt ${ALCAL_NLOPT_SOURCES})
  add_library(alcal::nlopt ALIAS alcal_nlopt)
  target_link_libraries(alcal_nlopt PUBLIC alcal_core PRIVATE NLopt::nlopt)
  target_compile_definitions(alcal_nlopt PUBLIC ALCAL_HAVE_NLOPT=1)
  alcal_warnings(alcal_nlopt)
endif()

# --- the CLI
if(ALCAL_BUILD_CLI)
  find_package(CLI11 REQUIRED)
  find_package(fmt REQUIRED)
  file(GLOB ALCAL_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
  add_executable(alcal ${ALCAL_CLI_SOURCES})
  target_link_libraries(alcal PRIVATE alcal_io CLI11::CLI11 fmt::fmt)
  if(ALCAL_NLOPT)
    target_link_libraries(alcal PRIVATE alcal_nlopt)
  endif()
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

# --- fuzz targets (clang): cmake -DCMAKE_CXX_COMPILER=clang++ -DALCAL_FUZZ=ON ... (tools/fuzz)
if(ALCAL_FUZZ)
  foreach(target csv robot grid model scenario cell)
    add_executable(fuzz_${target} tests/fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE alcal_io)
    target_include_directories(fuzz_${target} PRIVATE tests/fuzz)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
