# Benchmarks (not tests): bench_engine times the CPU engine in a settled packing at paper
# parameters and prints JSON; see the top of bench_engine.cpp for how to run it.
add_executable(bench_engine bench_engine.cpp)
target_include_directories(bench_engine PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_engine PRIVATE silo_engine silo_validation CLI11::CLI11)
target_compile_options(bench_engine PRIVATE -Wall -Wextra)

# list_stats: slots per particle, list lengths, touching fraction of a checkpoint (JSON).
add_executable(list_stats list_stats.cpp)
target_include_directories(list_stats PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(list_stats PRIVATE silo_engine nlohmann_json::nlohmann_json)
target_compile_options(list_stats PRIVATE -Wall -Wextra)

# plate_events: how often the bottom plate seen from below and the rim rule act in a discharge.
add_executable(plate_events plate_events.cpp)
target_include_directories(plate_events PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(plate_events PRIVATE silo_engine CLI11::CLI11)
target_compile_options(plate_events PRIVATE -Wall -Wextra)

# precision_replay: what discharge.precision would have saved a campaign's finished discharges.
add_executable(precision_replay precision_replay.cpp)
target_include_directories(precision_replay PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(precision_replay PRIVATE silo_campaign CLI11::CLI11)
target_compile_options(precision_replay PRIVATE -Wall -Wextra)

# precision_synthetic: the same stop rules on synthetic exit sequences of known error.
add_executable(precision_synthetic precision_synthetic.cpp)
target_include_directories(precision_synthetic PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(precision_synthetic PRIVATE silo_engine CLI11::CLI11)
target_compile_options(precision_synthetic PRIVATE -Wall -Wextra)
