# Header-only physics shared by both backends.
add_library(silo_physics INTERFACE)
target_include_directories(silo_physics INTERFACE ${PROJECT_SOURCE_DIR})

# The neighbour lists of a host state: the shared list kernels in OpenMP loops (the CPU backend's
# rebuild) and the lists rebuilt from their recorded reference when a checkpoint is loaded
# (engine/io) or a state renumbered (engine/protocols). Below every backend and engine/io.
add_library(silo_lists STATIC lists/list_restore.cpp)
target_include_directories(silo_lists PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_lists PUBLIC silo_physics OpenMP::OpenMP_CXX)
target_compile_options(silo_lists PRIVATE -Wall -Wextra)

# CPU (OpenMP) backend.
add_library(silo_cpu STATIC cpu/cpu_backend.cpp cpu/boundary_bodies.cpp)
target_include_directories(silo_cpu PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(silo_cpu PUBLIC silo_physics silo_lists OpenMP::OpenMP_CXX)
target_compile_options(silo_cpu PRIVATE -Wall -Wextra)

# Checkpoints are zstd-compressed (Debian: libzstd-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET GLOBAL libzstd)

# All of engine/io: run.h5 and its XDMF sidecar, checkpoints, LAMMPS data. The analysis links it
# without the engine; a checkpoint's load rebuilds the lists with silo_lists, no backend.
add_library(silo_io STATIC
  io/hdf5_shape.cpp io/run_file_hdf5.cpp io/run_file_reader.cpp io/run_file_writer.cpp io/run_file_xdmf.cpp
  io/checkpoint.cpp io/sealed_file.cpp io/lammps_data.cpp)
target_include_directories(silo_io PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(silo_io PUBLIC silo_physics ${HDF5_C_LIBRARIES} PRIVATE silo_lists PkgConfig::ZSTD)
target_compile_options(silo_io PRIVATE -Wall -Wextra)

# Configuration, protocols and the run driver (backend-independent).
add_library(silo_engine STATIC
  core/config.cpp
  protocols/initial_state.cpp
  protocols/particle_order.cpp
  run/run_driver.cpp
  run/batch_members.cpp
  run/run_records.cpp
  run/run_stop_rules.cpp
  run/run_persistence.cpp
  run/run_outputs.cpp
  run/precision_stop.cpp
  core/backend_factory.cpp
  core/batch.cpp
  core/names.cpp
  core/memory_estimate.cpp
  core/json_input.cpp)
target_include_directories(silo_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_engine PUBLIC silo_cpu silo_lists silo_io silo_flow_rate silo_analysis nlohmann_json::nlohmann_json)
target_compile_options(silo_engine PRIVATE -Wall -Wextra)

if(SILO_HAVE_CUDA)
  # The CUDA backend compiles the same physics headers with nvcc.
  add_library(silo_cuda STATIC
    cuda/cuda_backend.cu cuda/device_state.cu cuda/diagnostics.cu cuda/list_build.cu cuda/persistent_step.cu
    cuda/step_graph.cu cuda/work_list.cu)
  target_include_directories(silo_cuda PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(silo_cuda PUBLIC silo_physics CUDA::cudart_static)
  set_target_properties(silo_cuda PROPERTIES CUDA_SEPARABLE_COMPILATION OFF CUDA_STANDARD 17 CUDA_EXTENSIONS OFF)
  target_compile_definitions(silo_engine PUBLIC SILO_HAVE_CUDA=1)
  target_link_libraries(silo_engine PUBLIC silo_cuda)
endif()
