# Measurements computed from the engine's outputs (issue 4), for the database and the reports.
add_library(silo_analysis STATIC flow_rate.cpp)
target_include_directories(silo_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_analysis PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(silo_analysis PRIVATE -Wall -Wextra)
# coarse graining sources are appended below
