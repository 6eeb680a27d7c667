# Cross build for 32-bit ARM Linux, hard-float (armhf) with Debian's g++-arm-linux-gnueabihf;
# tests run under QEMU user mode (qemu-user). Used by tools/cross-test:
#   cmake -S . -B build-armhf --toolchain cmake/toolchains/arm-linux-gnueabihf.cmake -DALCAL_OPENMP=OFF ...
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)
# ctest and doctest's test discovery run the target's binaries through QEMU; the
# target's libc and libstdc++ live under /usr/arm-linux-gnueabihf.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm -L /usr/arm-linux-gnueabihf)
# Libraries come from the target's tree only; package configs and headers may come from
# the build machine too (Eigen, doctest and toml++ are used header-only).
set(CMAKE_FIND_ROOT_PATH /usr/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
