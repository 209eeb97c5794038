# Slurm scale-out (issue 7, docs/slurm.md). The first three need no Slurm daemon; end_to_end,
# kill and batched start a single-node Slurm of their own (tests/slurm/start_slurm.sh: installs slurm-wlm and munge
# with apt if missing, as root) and are skipped (exit 77) where that is impossible.
foreach(case dry_run split bad_options end_to_end kill batched)
  add_test(NAME slurm.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh $<TARGET_FILE:silo> ${case})
  set_tests_properties(slurm.${case} PROPERTIES TIMEOUT 300 LABELS slurm SKIP_RETURN_CODE 77)
endforeach()
# One Slurm at a time: its ports are fixed (16817/16818).
set_tests_properties(slurm.end_to_end slurm.kill slurm.batched PROPERTIES RESOURCE_LOCK silo_slurm)
