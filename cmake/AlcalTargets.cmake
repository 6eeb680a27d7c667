# Helpers that define alcal's targets: one library per area, the layering check,
# the warning and Eigen settings shared by every target of ours.

# Warnings for our own code; Eigen's headers come in as system headers (Eigen3::Eigen
# is an imported target), so its internals are not ours to warn about.
function(alcal_warnings target)
  target_compile_options(${target} PRIVATE $<BUILD_INTERFACE:-Wall -Wextra -Wpedantic>)
  if(ALCAL_WERROR)
    target_compile_options(${target} PRIVATE $<BUILD_INTERFACE:-Werror>)
  endif()
  # GCC 12's middle end reports false positives inside its own headers once they are
  # inlined into our code: maybe-uninitialized on `__m512d __Y = __Y` in avx512fintrin.h
  # (GCC PR 105593, fixed in 13), array-bounds for Eigen's masked packet load of a
  # 7-vector, and restrict inside std::string's operator+ (GCC PR 105329). Off for that
  # compiler only.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized -Wno-array-bounds -Wno-restrict)
  endif()
  if(NOT ALCAL_OPENMP)  # the OpenMP pragmas are meant to be ignored then
    target_compile_options(${target} PRIVATE -Wno-unknown-pragmas)
  endif()
endfunction()

# How our code uses Eigen, for our own targets only (a consumer of the installed
# library keeps its own Eigen settings):
# - no hidden threads: Eigen must not parallelize its products behind our back (our
#   OpenMP loops decide, and their results must not depend on the thread count);
# - the GEMM packing buffers of our layer sizes go on the stack, so predict() allocates nothing.
# These are PUBLIC on the library, so a consumer's code compiles Eigen's templates with the
# same settings (Eigen's inline templates are one symbol in the linked program: with other
# values, the linker could give our calls the consumer's copy or the other way round). On
# x86-64 two more make Eigen's types the same for any instruction set the consumer picks:
# EIGEN_MAX_STATIC_ALIGN_BYTES=16 fixes the layout of fixed-size vectorizable members (their
# alignment would otherwise follow the widest packet), EIGEN_MAX_ALIGN_BYTES=64 aligns every
# heap array to a cache line (AVX-512's width: the kernels' loads of a baseline build's
# arrays then never straddle two lines, as in a native build), and
# EIGEN_MALLOC_ALREADY_ALIGNED=0 the heap allocator: every side uses Eigen's own aligned
# allocator, whose free reads the block's origin from the block (whatever alignment each
# side asked for), where by default a baseline build uses plain malloc and an AVX-512 one
# Eigen's: a consumer built with -mavx512f freed the library's matrices with the wrong one
# (tests/consumer crashed so).
function(alcal_eigen_settings target)
  set(scope PRIVATE)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "STATIC_LIBRARY" OR type STREQUAL "SHARED_LIBRARY")
    set(scope PUBLIC)
  endif()
  target_compile_definitions(${target} ${scope} EIGEN_DONT_PARALLELIZE EIGEN_STACK_ALLOCATION_LIMIT=1048576)
  if(ALCAL_X86_KERNELS)
    target_compile_definitions(${target} ${scope} EIGEN_MAX_ALIGN_BYTES=64
                                                  EIGEN_MAX_STATIC_ALIGN_BYTES=16 EIGEN_MALLOC_ALREADY_ALIGNED=0)
  endif()
endfunction()

include(GNUInstallDirs)  # CMAKE_INSTALL_INCLUDEDIR, in the areas' install interface

set_property(GLOBAL PROPERTY ALCAL_AREA_GRAPH "")
set_property(GLOBAL PROPERTY ALCAL_LIBRARY_TARGETS "")

# alcal_area(NAME [DEPS area...] [AREA folder] [SOURCES file...] [EXTRA_SOURCES file...]
#            [EXCLUDE file...] [FMA])
# The library alcal_NAME (alias alcal::NAME) from src/<folder>/*.cpp (folder = NAME
# unless AREA says otherwise), linked PUBLIC to the libraries of its DEPS. FMA: the
# compiler may contract a*b+c into fused multiply-adds in this area (see below).
function(alcal_area name)
  cmake_parse_arguments(PARSE_ARGV 1 A "FMA" "AREA" "DEPS;SOURCES;EXTRA_SOURCES;EXCLUDE")
  if(NOT A_AREA)
    set(A_AREA ${name})
  endif()
  if(NOT A_SOURCES)
    file(GLOB A_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${A_AREA}/*.cpp)
    foreach(excluded IN LISTS A_EXCLUDE)
      list(FILTER A_SOURCES EXCLUDE REGEX "/${excluded}$")
    endforeach()
  endif()
  add_library(alcal_${name} ${A_SOURCES} ${A_EXTRA_SOURCES})
  add_library(alcal::${name} ALIAS alcal_${name})
  set_target_properties(alcal_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(alcal_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(alcal_${name} PUBLIC cxx_std_20)
  if(A_DEPS)
    list(TRANSFORM A_DEPS PREPEND alcal_ OUTPUT_VARIABLE dep_targets)
    target_link_libraries(alcal_${name} PUBLIC ${dep_targets})
  else()  # the root of the graph brings Eigen (and OpenMP) to every area
    target_link_libraries(alcal_${name} PUBLIC Eigen3::Eigen)
    # No -march for consumers, not even from an ALCAL_NATIVE build (whose library then runs
    # only on CPUs like the build machine's): EIGEN_MAX_ALIGN_BYTES (alcal_eigen_settings)
    # keeps Eigen's layouts independent of the flags.
    if(ALCAL_OPENMP)
      target_link_libraries(alcal_${name} PUBLIC OpenMP::OpenMP_CXX)
      target_compile_definitions(alcal_${name} PUBLIC ALCAL_HAVE_OPENMP=1)
    endif()
  endif()
  alcal_eigen_settings(alcal_${name})
  if(ALCAL_X86_KERNELS)  # the per-ISA variants of core/isa.hpp and core/isa_loops.hpp
    target_compile_definitions(alcal_${name} PRIVATE ALCAL_HAVE_X86_KERNELS=1)
  endif()
  # -fno-math-errno lets GCC vectorize sqrt in plain loops (Adam); nothing of ours reads
  # errno from math. -ffp-contract=off: no silent FMA contraction, so scalar arithmetic
  # (DIRECT's hull tests, which must equal NLopt's; the bookkeeping of every selector)
  # rounds the same on every machine and as in the reference implementations. The
  # network's area (FMA) contracts: its loops are compared against references with
  # tolerances, and its results stay the same for any thread count either way (a
  # portable x86-64 build has no FMA instructions, so its bits do not change).
  if(A_FMA)
    target_compile_options(alcal_${name} PRIVATE -fno-math-errno -ffp-contract=fast)
  else()
    target_compile_options(alcal_${name} PRIVATE -fno-math-errno -ffp-contract=off)
  endif()
  alcal_warnings(alcal_${name})
  add_dependencies(alcal_${name} alcal_layers)
  string(REPLACE ";" "+" deps "${A_DEPS}")
  set_property(GLOBAL APPEND PROPERTY ALCAL_AREA_GRAPH "${A_AREA}:${deps}")
  set_property(GLOBAL APPEND PROPERTY ALCAL_LIBRARY_TARGETS alcal_${name})
endfunction()

# alcal_isa_kernels(AREA ISA flags...): src/AREA/isa/*_ISA.cpp compiled with the flags of
# that instruction set into an object library that alcal_AREA links; the area's dispatcher
# (built with ALCAL_HAVE_X86_KERNELS) calls them when core/isa.hpp's active_isa() says so.
# tests/CMakeLists.txt checks that these objects define no weak (inline) symbol.
function(alcal_isa_kernels area isa)
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${area}/isa/*_${isa}.cpp)
  set(target alcal_${area}_${isa})
  add_library(${target} OBJECT ${sources})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON UNITY_BUILD OFF)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_compile_features(${target} PRIVATE cxx_std_20)
  # Intrinsics only, their fused multiply-adds explicit: no contraction of the rest.
  target_compile_options(${target} PRIVATE ${ARGN} -fno-math-errno -ffp-contract=off)
  alcal_warnings(${target})
  target_sources(alcal_${area} PRIVATE $<TARGET_OBJECTS:${target}>)
  set_property(GLOBAL APPEND PROPERTY ALCAL_ISA_OBJECT_TARGETS ${target})
endfunction()

# The build step that fails on a wrong-way include (cmake/CheckLayers.cmake).
function(alcal_layers_check)
  get_property(graph GLOBAL PROPERTY ALCAL_AREA_GRAPH)
  string(REPLACE ";" "|" graph "${graph}")
  add_custom_target(alcal_layers
    COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} "-DGRAPH=${graph}"
            -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake
    COMMENT "Checking that every include follows the area graph"
    VERBATIM)
endfunction()
