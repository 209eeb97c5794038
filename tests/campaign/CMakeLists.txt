# Campaign files and expansion (in-process), and campaigns run through the `silo` binary.
silo_add_test(test_campaign_file test_campaign_file.cpp)
target_link_libraries(test_campaign_file PRIVATE silo_campaign)
target_compile_definitions(test_campaign_file PRIVATE SILO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                      SILO_BINARY="$<TARGET_FILE:silo>")

silo_add_test(test_campaign_run test_campaign_run.cpp)
target_link_libraries(test_campaign_run PRIVATE silo_campaign)
target_compile_definitions(test_campaign_run PRIVATE SILO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     SILO_BINARY="$<TARGET_FILE:silo>")
add_dependencies(test_campaign_run silo)

silo_add_test(test_campaign_pack test_campaign_pack.cpp)
target_link_libraries(test_campaign_pack PRIVATE silo_campaign)
target_compile_definitions(test_campaign_pack PRIVATE SILO_BINARY="$<TARGET_FILE:silo>")
add_dependencies(test_campaign_pack silo)

silo_add_test(test_task_ids_kept test_task_ids_kept.cpp)
target_link_libraries(test_task_ids_kept PRIVATE silo_campaign)
target_compile_definitions(test_task_ids_kept PRIVATE SILO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

silo_add_test(test_in_run_measurement test_in_run_measurement.cpp)
target_link_libraries(test_in_run_measurement PRIVATE silo_campaign silo_engine)
silo_add_test(test_format test_format.cpp)
target_link_libraries(test_format PRIVATE silo_campaign)

# Children that cannot be started: spawn's message and the runner's pause (issue 41).
silo_add_test(test_child_start test_child_start.cpp)
target_link_libraries(test_child_start PRIVATE silo_campaign)
target_compile_definitions(test_child_start PRIVATE SILO_BINARY="$<TARGET_FILE:silo>")
add_dependencies(test_child_start silo)

silo_add_test(test_batch_joins test_batch_joins.cpp)
target_link_libraries(test_batch_joins PRIVATE silo_campaign)
target_compile_definitions(test_batch_joins PRIVATE SILO_BINARY="$<TARGET_FILE:silo>")
add_dependencies(test_batch_joins silo)

silo_add_test(test_run_lock test_run_lock.cpp)
target_link_libraries(test_run_lock PRIVATE silo_campaign)
# What the local runner and the Slurm worker do with an unfinished run before a child starts.
silo_add_test(test_resume_state test_resume_state.cpp)
target_link_libraries(test_resume_state PRIVATE silo_campaign)
# The Slurm worker's notes, read back by sync as hostile input (issue 41).
silo_add_test(test_slurm_notes test_slurm_notes.cpp)
target_link_libraries(test_slurm_notes PRIVATE silo_campaign)
