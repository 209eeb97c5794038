add_executable(silo main.cpp simulate_command.cpp extra_commands.cpp)
target_include_directories(silo PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(silo PRIVATE silo_engine CLI11::CLI11)
target_compile_options(silo PRIVATE -Wall -Wextra)
