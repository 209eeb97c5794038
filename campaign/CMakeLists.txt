# The campaign manager (issue 5): campaign files, task expansion, the runner and its workers,
# status and recovery. docs/campaign.md.
add_library(silo_campaign STATIC
  campaign_file.cpp
  campaign_dir.cpp
  child_process.cpp
  devices.cpp
  recovery.cpp
  run_analysis.cpp
  runner.cpp
  # --- Slurm scale-out (issue 7, docs/slurm.md) ---
  slurm.cpp
  # --- end Slurm ---
)
target_include_directories(silo_campaign PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_campaign PUBLIC silo_engine silo_db silo_analysis Threads::Threads)
target_compile_options(silo_campaign PRIVATE -Wall -Wextra)

# Orifice averages and a_eff need the coarse graining of silo_analysis; without it a stand-in
# records why they are missing (and the flow rate is still measured).
get_target_property(_silo_analysis_sources silo_analysis SOURCES)
if(_silo_analysis_sources MATCHES "orifice_averages\\.cpp")
  target_sources(silo_campaign PRIVATE orifice_measurement.cpp)
else()
  message(STATUS "silo: campaign without orifice averages (silo_analysis has no coarse graining)")
  target_sources(silo_campaign PRIVATE orifice_measurement_unavailable.cpp)
endif()
