# The Python module alcal (-DALCAL_PYTHON=ON): a package alcal/ holding the pybind11
# extension _alcal and the pure-Python parts. The build tree's package is in
# <build>/python (PYTHONPATH=<build>/python); `cmake --install` puts it into the system
# Python's dist-packages for the install prefix (see docs/python.md).

# The interpreter whose headers python3-dev installs; a pyenv or venv python on PATH
# may lack them or NumPy. -DPython_EXECUTABLE=... chooses another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the alcal module")
endif()
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)

file(GLOB ALCAL_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no LTO (it would re-optimize the static engine libraries and slow the link).
pybind11_add_module(_alcal MODULE NO_EXTRAS ${ALCAL_PYTHON_SOURCES})
target_link_libraries(_alcal PRIVATE alcal_experiment)
if(ALCAL_NLOPT)
  target_link_libraries(_alcal PRIVATE alcal_nlopt)
endif()
alcal_eigen_settings(_alcal)
alcal_warnings(_alcal)
set(ALCAL_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/alcal)
set_target_properties(_alcal PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ALCAL_PYTHON_PACKAGE_DIR})

# The pure-Python files beside the extension, copied at build time (edits need no reconfigure).
set(ALCAL_PYTHON_FILES __init__.py __init__.pyi py.typed)
set(copied)
foreach(f ${ALCAL_PYTHON_FILES})
  add_custom_command(OUTPUT ${ALCAL_PYTHON_PACKAGE_DIR}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/alcal/${f}
                             ${ALCAL_PYTHON_PACKAGE_DIR}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/alcal/${f})
  list(APPEND copied ${ALCAL_PYTHON_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(alcal_python_files ALL DEPENDS ${copied})
add_dependencies(_alcal alcal_python_files)

# Install into the directory of the prefix that this Python searches (Debian:
# <prefix>/lib/python3.X/dist-packages for /usr/local, lib/python3/dist-packages for /usr),
# else the standard site-packages (then PYTHONPATH must name it).
if(NOT DEFINED ALCAL_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${Python_EXECUTABLE} -c "
import sys, sysconfig
prefix = sys.argv[1].rstrip('/')
v = '%d.%d' % sys.version_info[:2]
for rel in ('lib/python%s/dist-packages' % v, 'lib/python3/dist-packages', 'lib/python%s/site-packages' % v):
    if prefix + '/' + rel in sys.path:
        break
else:
    rel = 'lib/python%s/site-packages' % v
print(rel)" ${CMAKE_INSTALL_PREFIX}
    OUTPUT_VARIABLE found OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  set(ALCAL_PYTHON_INSTALL_DIR ${found} CACHE STRING "Where the alcal Python package is installed (relative to the prefix)")
endif()
install(TARGETS _alcal LIBRARY DESTINATION ${ALCAL_PYTHON_INSTALL_DIR}/alcal COMPONENT python)
foreach(f ${ALCAL_PYTHON_FILES})
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/alcal/${f} DESTINATION ${ALCAL_PYTHON_INSTALL_DIR}/alcal COMPONENT python)
endforeach()

# The pytest suite as one ctest case. Under the sanitizers the uninstrumented interpreter
# loads the instrumented extension, so the ASan runtime is preloaded, and libstdc++ with it
# (ASan finds __cxa_throw only in libraries loaded before it starts: without it the first
# C++ exception aborts). CPython's own allocations alive at exit are not leaks of ours
# (detect_leaks=0).
if(ALCAL_BUILD_TESTS)
  set(env PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} PYTHONDONTWRITEBYTECODE=1 ALCAL_DATA_DIR=${PROJECT_SOURCE_DIR}/data
      ALCAL_BUILD_DIR=${PROJECT_BINARY_DIR} ALCAL_CMAKE=${CMAKE_COMMAND})
  if(TARGET alcal)
    list(APPEND env ALCAL_CLI=$<TARGET_FILE:alcal>)
  endif()
  if(ALCAL_SANITIZE)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")  # clang's runtime, with UBSan's handlers in it
      set(asan_runtime libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so)
    else()
      set(asan_runtime libasan.so)
    endif()
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${asan_runtime} OUTPUT_VARIABLE asan
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${asan}" OR NOT EXISTS "${asan}")
      message(FATAL_ERROR "the Python suite under the sanitizers preloads ${asan_runtime}, which "
                          "${CMAKE_CXX_COMPILER} does not find (-print-file-name)")
    endif()
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE stdcxx
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND env LD_PRELOAD=${asan}:${stdcxx} ASAN_OPTIONS=detect_leaks=0 ALCAL_SANITIZED=1)
  endif()
  add_test(NAME "python: pytest tests/python"
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties("python: pytest tests/python" PROPERTIES ENVIRONMENT "${env}" TIMEOUT 900
                       LABELS "slow;python")
endif()
