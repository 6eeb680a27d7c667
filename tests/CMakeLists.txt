# The external references (orocos-kdl's FK, NLopt's DIRECT, the CLI, the host's C
# compilers) are optional so that the suite also cross-builds for ARM (tools/cross-test):
# without them the test cases that compare against them are left out.
option(ALCAL_TEST_KDL "FK tests against orocos-kdl" ON)
find_package(doctest REQUIRED)
file(GLOB_RECURSE ALCAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(NOT ALCAL_BUILD_CLI)  # the CLI's tests and the C export's (they run alcal export)
  list(FILTER ALCAL_TEST_SOURCES EXCLUDE REGEX "/tests/(cli|export)/")
endif()
if(NOT ALCAL_TEST_KDL)  # the URDF reader's tests compare with KDL chains from kdl_parser
  list(FILTER ALCAL_TEST_SOURCES EXCLUDE REGEX "/tests/io/urdf_")
endif()
# Only the cases of some folders of tests/ (e.g. "kinematics;nn"): the second ARM target of
# tools/cross-test runs the areas where a 32-bit target can differ.
set(ALCAL_TEST_AREAS "" CACHE STRING "folders of tests/ whose cases are built; empty: all")
if(ALCAL_TEST_AREAS)
  list(JOIN ALCAL_TEST_AREAS "|" ALCAL_TEST_AREA_REGEX)
  list(FILTER ALCAL_TEST_SOURCES INCLUDE REGEX "/tests/(${ALCAL_TEST_AREA_REGEX})/")
endif()
# fuzz/fuzz_*.cpp are libFuzzer mains (ALCAL_FUZZ); fuzz/replay_test.cpp runs here.
add_executable(alcal-tests test_main.cpp test_support.cpp allocation_counter.cpp embedded/result_digests.cpp
               ${ALCAL_TEST_SOURCES})
target_include_directories(alcal-tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
if(ALCAL_BUILD_CLI)  # the settings table's command-line end (cli/settings_table_test.cpp)
  target_sources(alcal-tests PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/setting_options.cpp)
  target_include_directories(alcal-tests PRIVATE ${PROJECT_SOURCE_DIR}/src/cli)
  target_link_libraries(alcal-tests PRIVATE CLI11::CLI11)
endif()
if(CMAKE_CROSSCOMPILING)
  # doctest is header-only: its directory alone, not the build machine's /usr/include.
  find_path(ALCAL_DOCTEST_DIR doctest/doctest.h REQUIRED)
  file(CREATE_LINK ${ALCAL_DOCTEST_DIR}/doctest ${PROJECT_BINARY_DIR}/host-headers/doctest SYMBOLIC)
  target_include_directories(alcal-tests SYSTEM PRIVATE ${PROJECT_BINARY_DIR}/host-headers)
  target_link_libraries(alcal-tests PRIVATE alcal_experiment alcal_export)
else()
  target_link_libraries(alcal-tests PRIVATE alcal_experiment alcal_export doctest::doctest)
endif()
if(ALCAL_TEST_KDL)
  find_package(orocos_kdl REQUIRED)
  target_link_libraries(alcal-tests PRIVATE ${orocos_kdl_LIBRARIES})
  target_include_directories(alcal-tests PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_compile_definitions(alcal-tests PRIVATE ALCAL_HAVE_KDL=1)
  # kdl_parser builds KDL chains from the same URDF files (the URDF tests' reference). Its
  # CMake package drags in ROS's ament tooling, so the library is found directly.
  find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)
  find_path(KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp REQUIRED)
  target_link_libraries(alcal-tests PRIVATE ${KDL_PARSER_LIBRARY})
  target_include_directories(alcal-tests PRIVATE ${KDL_PARSER_INCLUDE_DIR})
  # Writes data/reference/icub_fk_kdl.csv (tools/make-fk-reference).
  add_executable(alcal-kdl-reference EXCLUDE_FROM_ALL kinematics/kdl_reference_main.cpp)
  target_link_libraries(alcal-kdl-reference PRIVATE alcal_io ${orocos_kdl_LIBRARIES})
  target_include_directories(alcal-kdl-reference PRIVATE ${orocos_kdl_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR})
  alcal_eigen_settings(alcal-kdl-reference)
endif()
if(ALCAL_NLOPT)
  target_link_libraries(alcal-tests PRIVATE alcal_nlopt NLopt::nlopt)
endif()
target_compile_definitions(alcal-tests PRIVATE
  ALCAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  ALCAL_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  ALCAL_CLI_PATH="$<$<TARGET_EXISTS:alcal>:$<TARGET_FILE:alcal>>")
alcal_eigen_settings(alcal-tests)
alcal_warnings(alcal-tests)
# The suite functions must round as in the reference runs (no FMA contraction).
target_compile_options(alcal-tests PRIVATE -ffp-contract=off)
# ctest labels (docs/install.md): a doctest case's suite becomes its label
# (TEST_CASE("..." * doctest::test_suite("slow"))); the scripts' cases are labelled below.
# `tools/test --quick` runs ctest -LE slow; `tools/test` runs every label.
# tests/suite_labels.cmake lists each suite's cases once after each link (ADD_LABELS would
# run the binary once per case); cross builds, which run it under QEMU and select their
# cases by name (tools/cross-test), go without the labels.
include(doctest)
doctest_discover_tests(alcal-tests)
if(NOT CMAKE_CROSSCOMPILING)
  set(ALCAL_SUITE_LABELS ${CMAKE_CURRENT_BINARY_DIR}/alcal-tests-suite-labels.cmake)
  add_custom_command(TARGET alcal-tests POST_BUILD
    COMMAND ${CMAKE_COMMAND} -D TEST_EXECUTABLE=$<TARGET_FILE:alcal-tests> -D SUITES=slow,fuzz
            -D OUTPUT=${ALCAL_SUITE_LABELS} -P ${CMAKE_CURRENT_SOURCE_DIR}/suite_labels.cmake
    VERBATIM)
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${ALCAL_SUITE_LABELS})
endif()
if(ALCAL_BUILD_CLI)
  # `workflow` and `cluster`: the scripts around the binary, run by the Release suite only
  # (the sanitizer stage checks the binary itself through tests/cli).
  add_test(NAME "tools/experiment-parallel merges to the sequential summary"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_parallel_test.sh $<TARGET_FILE:alcal>)
  set_tests_properties("tools/experiment-parallel merges to the sequential summary"
                       PROPERTIES LABELS workflow)
  # A real one-node SLURM cluster (munge, slurmctld, slurmd) started by the test; exit 77
  # (skipped, with the reason printed) only where SLURM cannot start. About 20-35 s in
  # Release; its ASan run on a loaded machine took over 170 s, hence the timeout.
  add_test(NAME "tools/slurm/experiment.sbatch on a one-node SLURM cluster: scancel, resubmit, merge"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:alcal>)
  set_tests_properties("tools/slurm/experiment.sbatch on a one-node SLURM cluster: scancel, resubmit, merge"
                       PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS "slow;cluster")
endif()
if(TARGET alcal)
  add_test(NAME "alcal report: well-formed, offline, rendered by headless Chromium"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.sh $<TARGET_FILE:alcal>)
  set_tests_properties("alcal report: well-formed, offline, rendered by headless Chromium"
                       PROPERTIES LABELS "browser;slow" TIMEOUT 300)
  add_test(NAME "docs/cli.md is what tools/gen-cli-docs makes of the current alcal --help"
           COMMAND bash ${PROJECT_SOURCE_DIR}/tools/gen-cli-docs $<TARGET_FILE:alcal> --check)
  # The real-robot walkthrough (docs/real-robot.md) at a small size: every round must lower
  # the hybrid model's error on the true robot, the last one 20 times below the nominal's.
  add_test(NAME "tools/walkthrough: every round improves the calibrated model of the stand-in robot"
           COMMAND bash ${PROJECT_SOURCE_DIR}/tools/walkthrough --alcal $<TARGET_FILE:alcal> --rounds 25,25,50
                   --pool 2000 --test 300 --out ${CMAKE_CURRENT_BINARY_DIR}/walkthrough --check 20)
  set_tests_properties("tools/walkthrough: every round improves the calibrated model of the stand-in robot"
                       PROPERTIES LABELS "slow;workflow")
endif()
# Digests of the library's results, to compare the bytes of machines (tools/cross-test).
add_executable(alcal-digests EXCLUDE_FROM_ALL embedded/digests_main.cpp embedded/result_digests.cpp)
target_include_directories(alcal-digests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(alcal-digests PRIVATE alcal_io)
alcal_eigen_settings(alcal-digests)
# The suite's rounding (see above): the digests test and this program must agree.
target_compile_options(alcal-digests PRIVATE -ffp-contract=off)
alcal_warnings(alcal-digests)
# The installed package works for a project outside the tree (a sanitized build would
# need the consumer linked with the sanitizer runtime too; the packaging is the same).
if(NOT ALCAL_SANITIZE AND TARGET alcal)  # not in cross builds: no CLI there
  add_test(NAME "installed package: a find_package(alcal) consumer computes the CLI's poses"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR} $<TARGET_FILE:alcal>)
  set_tests_properties("installed package: a find_package(alcal) consumer computes the CLI's poses"
                       PROPERTIES LABELS slow)
endif()
# The objects built for AVX2 or AVX-512 share no symbol with the baseline's (a sanitized
# build adds its own instrumentation symbols, hence not there).
get_property(ALCAL_ISA_OBJECT_TARGETS GLOBAL PROPERTY ALCAL_ISA_OBJECT_TARGETS)
if(ALCAL_ISA_OBJECT_TARGETS AND NOT ALCAL_SANITIZE)
  set(objects "")
  foreach(target IN LISTS ALCAL_ISA_OBJECT_TARGETS)
    list(APPEND objects $<TARGET_OBJECTS:${target}>)
  endforeach()
  add_test(NAME "the kernels' AVX2 and AVX-512 objects define no weak symbol"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/isa_objects_test.sh ${objects} COMMAND_EXPAND_LISTS)
endif()
# The layering check fails on a wrong-way include (a scratch tree with one).
add_test(NAME "layering check rejects a wrong-way include"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers_test.sh ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
# The bytes users see, pinned across refactorings (tests/output_bytes.sh), once per
# instruction-set variant of the kernels (core/isa.hpp; ALCAL_ISA forces each), each with its
# record: tests/output_bytes/<processor>-<variant>.sha256. The rest of the build targets the
# baseline, which every x86-64 machine reproduces, and GCC 12.2 and clang 14 were found to
# give the same bytes (-ffp-contract=off, no fast math): the cases run in such builds
# (tools/test's sanitizer stage is one); another compiler's rounding is unknown. A variant
# this CPU cannot run is reported as skipped (exit 77), not failed.
if((CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION MATCHES "^12\\.2\\.")
   OR (CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND CMAKE_CXX_COMPILER_VERSION MATCHES "^14\\."))
  set(ALCAL_OUTPUT_RECORDED_COMPILER ON)
endif()
if(TARGET alcal AND NOT ALCAL_NATIVE AND ALCAL_OUTPUT_RECORDED_COMPILER)
  if(ALCAL_X86_KERNELS)
    set(variants generic avx2 avx512)
  else()
    set(variants generic)
  endif()
  foreach(isa IN LISTS variants)
    set(record ${CMAKE_CURRENT_SOURCE_DIR}/output_bytes/${CMAKE_SYSTEM_PROCESSOR}-${isa}.sha256)
    if(EXISTS ${record})
      set(name "output bytes (${isa} kernels): fixed runs of every command keep their recorded SHA-256")
      add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/output_bytes.sh $<TARGET_FILE:alcal> ${record})
      set_tests_properties(${name} PROPERTIES ENVIRONMENT ALCAL_ISA=${isa} SKIP_RETURN_CODE 77
                                              TIMEOUT 900 LABELS slow)
    endif()
  endforeach()
endif()
