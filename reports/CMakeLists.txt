# Reports (issue 6): figures, tables and the claims check of a campaign database.
# docs/reports.md describes what `silo report` writes.

# The reference data is compiled in, so that an installed `silo` needs no source tree; editing
# the JSON re-runs CMake and rebuilds.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/reference/paper_claims.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/reference/paper_claims.json SILO_PAPER_CLAIMS_JSON)
configure_file(embedded_claims.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_claims.cpp @ONLY)

add_library(silo_reports STATIC
  text_escape.cpp
  campaign_data.cpp
  statistics.cpp
  fits.cpp
  summary.cpp
  experiment.cpp
  tables.cpp
  gnuplot.cpp
  figure_layout.cpp
  figures.cpp
  flow_rate_vs_orifice_figures.cpp
  orifice_figures.cpp
  field_frames.cpp
  field_map_grid.cpp
  field_figures.cpp
  field_bin_figures.cpp
  silo_picture.cpp
  bottom_layer.cpp
  claims.cpp
  claims_flow.cpp
  claims_fields.cpp
  claims_experiment.cpp
  nematic_baseline.cpp
  report_tables.cpp
  report.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_claims.cpp
)
target_include_directories(silo_reports PUBLIC ${PROJECT_SOURCE_DIR})
# silo_io: the run files (run.h5) for the picture of the silo, and HDF5 for the CG field files;
# silo_analysis: coarse graining at the instants asked for, streamlines, the bottom layer's angle.
target_link_libraries(silo_reports PUBLIC silo_db silo_io silo_analysis silo_process Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(silo_reports PRIVATE -Wall -Wextra)
