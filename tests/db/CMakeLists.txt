silo_add_test(test_db test_db.cpp)
target_link_libraries(test_db PRIVATE silo_db)
