// The campaign database schema, versioned with PRAGMA user_version. Migrations are applied in
// order, all of them in one transaction, when a database is opened: a file is always at one of
// the versions listed here, never half-way. docs/database.md describes every table.
#pragma once

#include <span>
#include <string_view>

#include "db/sqlite.hpp"

namespace silo::db {

struct Migration {
    int version;  // user_version once applied; strictly increasing from 1
    std::string_view description;
    std::string_view sql;  // may hold several statements
};

// The migrations of this build, oldest first. Never edit a released one: append a new one.
std::span<const Migration> schema_migrations();
int latest_schema_version();

struct MigrationResult {
    int from_version;
    int to_version;
};

// Brings the database up to the last of `migrations` in one BEGIN IMMEDIATE transaction, so
// processes opening a new file at the same time do not both migrate it. Throws if the file is
// newer than this build (a downgrade would misread it).
MigrationResult apply_migrations(Connection& connection, std::span<const Migration> migrations);
inline MigrationResult apply_migrations(Connection& connection) {
    return apply_migrations(connection, schema_migrations());
}

int schema_version(Connection& connection);

}  // namespace silo::db
