# The campaign database: SQLite schema, task queue and results (docs/database.md).
add_library(silo_db STATIC
  sqlite.cpp
  disk_full.cpp
  schema.cpp
  timestamp.cpp
  sha256.cpp
  campaign_db.cpp
  campaign_db_export.cpp
  campaign_db_queries.cpp
  campaign_db_tasks.cpp
)
target_include_directories(silo_db PUBLIC ${PROJECT_SOURCE_DIR})
# SHA-256 from OpenSSL's libcrypto (Debian: libssl-dev).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(silo_db PUBLIC SQLite::SQLite3 nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto)
