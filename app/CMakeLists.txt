add_executable(silo main.cpp simulate_command.cpp extra_commands.cpp campaign_command.cpp cg_command.cpp selftest_command.cpp export_command.cpp)
target_include_directories(silo PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(silo PRIVATE silo_engine CLI11::CLI11 silo_campaign silo_analysis silo_validation)
target_compile_options(silo PRIVATE -Wall -Wextra)

# `silo report` (reports/, app/report_command.cpp) when the reports module is built.
if(TARGET silo_reports)
  target_sources(silo PRIVATE report_command.cpp)
  target_link_libraries(silo PRIVATE silo_reports)
  target_compile_definitions(silo PRIVATE SILO_HAVE_REPORT_COMMAND=1)
endif()
