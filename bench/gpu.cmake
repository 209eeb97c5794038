# GPU benchmark (built when the CUDA backend is).
if(SILO_HAVE_CUDA)
  add_executable(bench_gpu bench/bench_gpu.cpp)
  target_include_directories(bench_gpu PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_gpu PRIVATE silo_engine CLI11::CLI11 CUDA::cudart_static)
endif()
