add_executable(silo main.cpp simulate_command.cpp extra_commands.cpp campaign_command.cpp)
target_include_directories(silo PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(silo PRIVATE silo_engine CLI11::CLI11 silo_campaign)
target_compile_options(silo PRIVATE -Wall -Wextra)
