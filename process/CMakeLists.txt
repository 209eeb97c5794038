# Starting other programs (process/child_process.hpp): below the campaign runner and the
# reports, which both start children, so that neither depends on the other for it.
add_library(silo_process STATIC child_process.cpp)
target_include_directories(silo_process PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(silo_process PRIVATE -Wall -Wextra)
