silo_add_test(test_db test_db.cpp)
target_link_libraries(test_db PRIVATE silo_db)
silo_add_test(test_campaign_point test_campaign_point.cpp)
target_link_libraries(test_campaign_point PRIVATE silo_db)
# A full disk as the database sees it, and the writes it must leave whole (issue 41).
silo_add_test(test_disk_full test_disk_full.cpp)
target_link_libraries(test_disk_full PRIVATE silo_db)
