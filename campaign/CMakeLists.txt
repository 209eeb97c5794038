# The campaign manager (issue 5): campaign files, task expansion, the runner and its workers,
# status and recovery. docs/campaign.md.
add_library(silo_campaign STATIC
  campaign_file.cpp
  campaign_file_pieces.cpp
  campaign_file_runs.cpp
  campaign_pack.cpp
  campaign_merge.cpp
  batching.cpp
  batch_joins.cpp
  campaign_dir.cpp
  child_process.cpp
  devices.cpp
  integrity.cpp
  recovery.cpp
  resume_state.cpp
  run_analysis.cpp
  orifice_measurement.cpp
  runner.cpp
  runner_batch.cpp
  runner_stop.cpp
  runner_supervisor.cpp
  runner_task.cpp
  slurm_notes.cpp
  slurm_records.cpp
  slurm_submit.cpp
  slurm_sync.cpp
  slurm_worker.cpp
)
target_include_directories(silo_campaign PUBLIC ${PROJECT_SOURCE_DIR})
# Packs are tar + zstd through libarchive (Debian: libarchive-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBARCHIVE REQUIRED IMPORTED_TARGET GLOBAL libarchive)
target_link_libraries(silo_campaign PUBLIC silo_engine silo_db silo_analysis silo_process Threads::Threads PkgConfig::LIBARCHIVE)
target_compile_options(silo_campaign PRIVATE -Wall -Wextra)

