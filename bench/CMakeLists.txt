find_package(benchmark REQUIRED)
file(GLOB ALCAL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
add_executable(alcal-bench ${ALCAL_BENCH_SOURCES})
target_link_libraries(alcal-bench PRIVATE alcal_io benchmark::benchmark_main)
if(ALCAL_NLOPT)
  target_link_libraries(alcal-bench PRIVATE alcal_nlopt NLopt::nlopt)
endif()
alcal_eigen_settings(alcal-bench)
alcal_warnings(alcal-bench)
target_compile_definitions(alcal-bench PRIVATE ALCAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_compile_options(alcal-bench PRIVATE -ffp-contract=off)
if(ALCAL_BENCH_TORCH)
  # Debian's libtorch-dev (LibTorch 1.13); install libopenblas0-openmp beside it, or
  # LibTorch falls back to the reference BLAS and is an unfair peer.
  find_package(Torch REQUIRED)
  target_sources(alcal-bench PRIVATE torch_peer.cpp)
  target_link_libraries(alcal-bench PRIVATE ${TORCH_LIBRARIES})
endif()
# Scale entries (pools of 10^7, DIRECT to 10^7 evaluations; minutes and GBs): their own
# executable, one entry per process (tools/scale-bench), so the peak RSS is the entry's.
add_executable(alcal-scale-bench scale.cpp)
target_link_libraries(alcal-scale-bench PRIVATE alcal_io benchmark::benchmark_main)
alcal_eigen_settings(alcal-scale-bench)
alcal_warnings(alcal-scale-bench)
# The pretraining-accuracy study behind the default preset (tools/pretrain-study).
add_executable(alcal-pretrain-study pretrain_study.cpp)
target_link_libraries(alcal-pretrain-study PRIVATE alcal_io)
alcal_eigen_settings(alcal-pretrain-study)
alcal_warnings(alcal-pretrain-study)
