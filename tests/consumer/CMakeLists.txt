# A project outside alcal that uses an installed alcal the way a user would:
#   cmake --install build --prefix P && cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=P
cmake_minimum_required(VERSION 3.25)
project(alcal_consumer LANGUAGES CXX)
find_package(alcal 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE alcal::calib alcal::io)
