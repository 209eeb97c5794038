#include "db/schema.hpp"

#include <sqlite3.h>

#include <string>

namespace silo::db {

namespace {

// Version 1. Timestamps are ISO-8601 UTC text with milliseconds ("2024-05-01T12:00:00.000Z"):
// readable in sqlite3, and ordered correctly as plain strings. The defaults produce the same
// format for rows typed in by hand; the library always writes its own clock's time.
constexpr std::string_view kSchemaV1 = R"sql(
CREATE TABLE campaign (
    id           INTEGER PRIMARY KEY CHECK (id = 1),  -- exactly one row
    name         TEXT NOT NULL,
    config       TEXT NOT NULL,                       -- the campaign file, JSON
    code_version TEXT NOT NULL,
    host         TEXT NOT NULL,
    created_at   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    updated_at   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE tasks (
    id           TEXT PRIMARY KEY,                    -- stable id from the resolved parameters
    kind         TEXT NOT NULL CHECK (kind IN ('fill', 'discharge')),
    params       TEXT NOT NULL,                       -- resolved parameters, JSON
    shape        TEXT NOT NULL,
    aspect_ratio REAL NOT NULL,                       -- L/d
    orifice_mm   REAL,                                -- NULL for fills
    rotation_hz  REAL,                                -- NULL for fills
    seed         INTEGER NOT NULL,
    -- DEFERRABLE: a batch may insert a discharge before its fill; checked at COMMIT.
    depends_on   TEXT REFERENCES tasks(id) DEFERRABLE INITIALLY DEFERRED
                      CHECK (depends_on IS NULL OR depends_on <> id),
    state        TEXT NOT NULL DEFAULT 'pending'
                      CHECK (state IN ('pending', 'running', 'done', 'failed')),
    attempts     INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),
    max_attempts INTEGER NOT NULL DEFAULT 3 CHECK (max_attempts >= 1),
    created_at   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    started_at   TEXT,
    finished_at  TEXT,
    heartbeat_at TEXT,
    worker       TEXT,                                -- holder while running, else the last one
    error        TEXT,                                -- reason of the last failure
    run_dir      TEXT,                                -- relative to the campaign directory
    CHECK (state <> 'running' OR (worker IS NOT NULL AND heartbeat_at IS NOT NULL))
);
CREATE INDEX tasks_by_state ON tasks (state, kind);
CREATE INDEX tasks_by_dependency ON tasks (depends_on);
CREATE INDEX tasks_by_point ON tasks (shape, orifice_mm, rotation_hz, seed);

CREATE TABLE results (
    task_id             TEXT PRIMARY KEY REFERENCES tasks(id) ON DELETE CASCADE,
    q_kg_s              REAL,     -- discharge rate over the stationary window
    q_err_kg_s          REAL,     -- its standard error (one run)
    q_particles_s       REAL,
    window_begin        REAL,     -- stationary window, simulated seconds
    window_end          REAL,
    excluded_time       REAL,     -- seconds cut out as clogs
    clog_count          INTEGER,  -- intervals cut out
    flowing_fraction    REAL,
    exits               INTEGER,  -- particles that left through the orifice
    classification      TEXT,     -- continuous, intermittent, permanent_clog or no_flow
    wall_time_s         REAL,
    particle_steps_per_s REAL,
    json                TEXT NOT NULL DEFAULT '{}'  -- everything else, JSON object
);

CREATE TABLE orifice_averages (
    task_id  TEXT NOT NULL REFERENCES tasks(id) ON DELETE CASCADE,
    quantity TEXT NOT NULL,        -- phi, v_z, p_k, O_rr, O_tt, O_zz, S, ...
    value    REAL NOT NULL,
    error    REAL,
    PRIMARY KEY (task_id, quantity)
);

CREATE TABLE aeff_profiles (
    task_id      TEXT NOT NULL REFERENCES tasks(id) ON DELETE CASCADE,
    z_over_d     REAL NOT NULL,    -- bin centre, height over the orifice diameter
    a_eff_over_g REAL NOT NULL,
    count        INTEGER NOT NULL  -- samples in the bin
);
CREATE INDEX aeff_profiles_by_task ON aeff_profiles (task_id, z_over_d);

CREATE TABLE artifacts (
    task_id    TEXT NOT NULL REFERENCES tasks(id) ON DELETE CASCADE,
    kind       TEXT NOT NULL,      -- checkpoint, exit_log, snapshots, fields, ...
    path       TEXT NOT NULL,      -- relative to the campaign directory
    size_bytes INTEGER NOT NULL,
    sha256     TEXT NOT NULL,      -- lower-case hex
    PRIMARY KEY (task_id, path)
);

CREATE TABLE events (
    id      INTEGER PRIMARY KEY AUTOINCREMENT,  -- never reused: the order things happened
    at      TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    task_id TEXT REFERENCES tasks(id) ON DELETE SET NULL,
    worker  TEXT,
    kind    TEXT NOT NULL,
    message TEXT NOT NULL DEFAULT ''
);
CREATE INDEX events_by_task ON events (task_id);

-- One row per finished task with its parameters: what `silo campaign export` and people
-- without SQL want to see.
CREATE VIEW results_with_params AS
SELECT t.id AS task_id, t.kind, t.shape, t.aspect_ratio, t.orifice_mm, t.rotation_hz, t.seed,
       r.q_kg_s, r.q_err_kg_s, r.q_particles_s, r.window_begin, r.window_end, r.excluded_time,
       r.clog_count, r.flowing_fraction, r.exits, r.classification, r.wall_time_s,
       r.particle_steps_per_s, t.attempts, t.finished_at, t.run_dir, r.json
FROM results r JOIN tasks t ON t.id = r.task_id
ORDER BY t.kind, t.shape, t.aspect_ratio, t.orifice_mm, t.rotation_hz, t.seed;
)sql";

constexpr Migration kMigrations[] = {
    {1, "initial schema", kSchemaV1},
};

}  // namespace

std::span<const Migration> schema_migrations() { return kMigrations; }

int latest_schema_version() { return kMigrations[std::size(kMigrations) - 1].version; }

int schema_version(Connection& connection) {
    Statement query = connection.prepare("PRAGMA user_version");
    query.step();
    return query.get<int>(0);
}

MigrationResult apply_migrations(Connection& connection, std::span<const Migration> migrations) {
    const int target = migrations.empty() ? 0 : migrations.back().version;
    Transaction transaction(connection);
    // Read inside the write transaction: another process may have migrated while we waited.
    const int current = schema_version(connection);
    if (current > target)
        throw SqliteError(SQLITE_ERROR,
                          "database schema version " + std::to_string(current) +
                              " is newer than this build knows (" + std::to_string(target) +
                              "); use a newer silo",
                          "PRAGMA user_version");
    if (current == 0) {
        // A file at version 0 is new only if it holds nothing: migrating another program's
        // database would add our tables to it (and then misread it as a campaign).
        Statement objects = connection.prepare("SELECT COUNT(*) FROM sqlite_master");
        objects.step();
        if (objects.get<int64_t>(0) > 0)
            throw SqliteError(SQLITE_ERROR,
                              "the file is an SQLite database of another program (it has tables but no "
                              "campaign schema version); it is left as it is",
                              "PRAGMA user_version");
    }
    int previous = 0;
    for (const Migration& migration : migrations) {
        if (migration.version <= previous)
            throw SqliteError(SQLITE_MISUSE, "migration versions must increase",
                              std::string(migration.description));
        previous = migration.version;
        if (migration.version <= current) continue;
        connection.exec(migration.sql);
        // A PRAGMA takes no bound parameters; the version is a constant of this build, never
        // data from outside.
        connection.exec("PRAGMA user_version = " + std::to_string(migration.version));
    }
    transaction.commit();
    return {current, target};
}

}  // namespace silo::db
