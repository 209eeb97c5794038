# Header-only physics shared by both backends.
add_library(silo_physics INTERFACE)
target_include_directories(silo_physics INTERFACE ${PROJECT_SOURCE_DIR})
