# The analytic and bitwise checks shared by `silo selftest` and the test suite.
add_library(silo_validation STATIC
  check_row.cpp
  collisions.cpp
  incline.cpp
  turntable.cpp
  free_rotation.cpp
  state_compare.cpp
  discharge_checks.cpp
  selftest.cpp)
target_include_directories(silo_validation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_validation PUBLIC silo_engine)
target_compile_options(silo_validation PRIVATE -Wall -Wextra)
