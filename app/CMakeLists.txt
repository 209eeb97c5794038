add_executable(silo main.cpp simulate_command.cpp export_command.cpp campaign_command.cpp cg_command.cpp
  selftest_command.cpp report_command.cpp)
target_include_directories(silo PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(silo PRIVATE silo_engine CLI11::CLI11 silo_campaign silo_analysis silo_validation silo_reports)
target_compile_options(silo PRIVATE -Wall -Wextra)
