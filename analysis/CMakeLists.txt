# The flow rate on its own: the run driver's stop on precision measures Q with it too, so the Q
# that ends a run is the Q the analysis reports.
add_library(silo_flow_rate STATIC flow_rate.cpp)
target_include_directories(silo_flow_rate PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_flow_rate PUBLIC nlohmann_json::nlohmann_json)
target_compile_options(silo_flow_rate PRIVATE -Wall -Wextra)

# Measurements computed from the engine's outputs, for the database and the reports.
add_library(silo_analysis STATIC coarse_graining.cpp cg_kernel.cpp cg_fields.cpp cg_reference.cpp
  orifice_averages.cpp cg_output.cpp run_snapshots.cpp streamlines.cpp bottom_alignment.cpp
  in_run_analysis.cpp in_run_state.cpp in_run_file.cpp field_bins.cpp field_sums_bytes.cpp closed_field_sums.cpp hdf5_helpers.cpp)
target_include_directories(silo_analysis PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(silo_analysis PUBLIC silo_flow_rate silo_io Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX ${HDF5_C_LIBRARIES})
target_compile_options(silo_analysis PRIVATE -Wall -Wextra)

# Timing of the coarse graining of one 10k-particle / 30k-contact snapshot (not built by default):
#   cmake --build build --target cg_speed && build/analysis/cg_speed
add_executable(cg_speed EXCLUDE_FROM_ALL tools/cg_speed.cpp)
target_link_libraries(cg_speed PRIVATE silo_analysis)
