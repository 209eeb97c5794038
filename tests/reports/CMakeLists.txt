# Tests of the reports module (issue 6): fits, and whole reports from synthetic databases.
silo_add_test(test_report_fits test_fits.cpp)
target_link_libraries(test_report_fits PRIVATE silo_reports)

silo_add_test(test_report_aeff_errors test_aeff_errors.cpp)
target_link_libraries(test_report_aeff_errors PRIVATE silo_reports)

silo_add_test(test_gnuplot_runs test_gnuplot_runs.cpp)
target_link_libraries(test_gnuplot_runs PRIVATE silo_reports)

silo_add_test(test_report test_report.cpp synthetic_campaign.cpp)
target_include_directories(test_report PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_report PRIVATE silo_reports)

# The subcommand, compiled here from app/ until it is part of the silo executable.
silo_add_test(test_field_maps test_field_maps.cpp synthetic_campaign.cpp)
target_include_directories(test_field_maps PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_field_maps PRIVATE silo_reports)

silo_add_test(test_report_command test_report_command.cpp synthetic_campaign.cpp
              ${PROJECT_SOURCE_DIR}/app/report_command.cpp)
target_include_directories(test_report_command PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# report_command.cpp checks the database and the artifacts first (campaign/integrity.hpp).
target_link_libraries(test_report_command PRIVATE silo_reports silo_campaign CLI11::CLI11)

silo_add_test(test_claims test_claims.cpp)
target_link_libraries(test_claims PRIVATE silo_reports)
silo_add_test(test_map_order test_map_order.cpp)
target_link_libraries(test_map_order PRIVATE silo_reports)
