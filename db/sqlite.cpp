#include "db/sqlite.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <sqlite3.h>

#include <thread>
#include <utility>

namespace silo::db {
namespace fs = std::filesystem;

namespace {

std::string describe(int code, const std::string& message, const std::string& sql, int system_errno) {
    std::string text = "sqlite error " + std::to_string(code) + " (" + sqlite3_errstr(code) +
                       "): " + message;
    if (system_errno != 0) text += " (" + std::string(std::strerror(system_errno)) + ")";
    if (!sql.empty()) text += " [SQL: " + sql + "]";
    return text;
}

// The system's errno behind an I/O error or a file that cannot be opened; 0 for any other error.
// `errno_after` is errno as the failed call left it (set to 0 before it): SQLite's own record,
// sqlite3_system_errno, stays 0 after a write to the write-ahead log that the system refused
// (SQLite 3.40), so it only stands in where the call left none.
int system_errno_of(sqlite3* db, int code, int errno_after) {
    const int primary = code & 0xff;
    if (primary != SQLITE_IOERR && primary != SQLITE_CANTOPEN) return 0;
    if (errno_after != 0) return errno_after;
    return db ? sqlite3_system_errno(db) : 0;
}

[[noreturn]] void throw_error(sqlite3* db, int code, std::string_view sql, int errno_after) {
    const std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(code);
    throw SqliteError(code, message, std::string(sql), system_errno_of(db, code, errno_after));
}

// Switching a new file to WAL needs an exclusive lock, and SQLite reports SQLITE_BUSY for it
// at once, without the busy handler, when other processes are opening the same new file at the
// same moment. So retry here, for as long as the busy timeout would have waited. (Once set, WAL
// is recorded in the file and later opens do not contend.)
std::string switch_to_wal(Connection& connection, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
        try {
            Statement journal = connection.prepare("PRAGMA journal_mode=WAL");
            return journal.step() ? journal.get<std::string>(0) : "";
        } catch (const SqliteError& e) {
            const int primary = e.code() & 0xff;
            const bool contended = primary == SQLITE_BUSY || primary == SQLITE_LOCKED;
            if (!contended || std::chrono::steady_clock::now() >= deadline) throw;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
}

}  // namespace

SqliteError::SqliteError(int code, std::string message, std::string sql, int system_errno)
    : std::runtime_error(describe(code, message, sql, system_errno)),
      code_(code),
      message_(std::move(message)),
      sql_(std::move(sql)),
      system_errno_(system_errno) {}

// ---- Connection -------------------------------------------------------------------------------

Connection Connection::open(const std::filesystem::path& path, const ConnectionOptions& options) {
    sqlite3* raw = nullptr;
    if (options.read_only) {
        std::error_code ec;
        const bool has_wal = std::filesystem::exists(path.string() + "-wal", ec);
        // A URI: the path with '%', '?' and '#' escaped, so that a name cannot add parameters.
        std::string uri = "file:";
        for (const char c : std::filesystem::absolute(path).string()) {
            if (c == '%' || c == '?' || c == '#') {
                char hex[4];
                std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned char>(c));
                uri += hex;
            } else {
                uri += c;
            }
        }
        // A -wal without its -shm (a copy that left it behind, a crash before a read-only
        // mount): SQLite must create the -shm to read the log, and cannot here. The log may
        // hold the newest commits, so it is not ignored either: say what is needed.
        const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
        if (has_wal && !fs::exists(path.string() + "-shm", ec) && ::access(dir.c_str(), W_OK) != 0)
            throw SqliteError(SQLITE_CANTOPEN,
                              "its write-ahead log (" + path.filename().string() +
                                  "-wal: commits not yet in the database) needs a " + path.filename().string() +
                                  "-shm, which is missing and cannot be made in this read-only directory; "
                                  "open the campaign once where it can be written, or copy it",
                              "");
        if (!has_wal) uri += "?immutable=1";
        errno = 0;
        const int rc = sqlite3_open_v2(uri.c_str(), &raw, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
        const int errno_after = errno;
        Connection connection(raw);
        if (rc != SQLITE_OK) throw_error(raw, rc, "open " + path.string() + " (read-only)", errno_after);
        sqlite3_extended_result_codes(raw, 1);
        sqlite3_busy_timeout(raw, static_cast<int>(options.busy_timeout.count()));
        connection.exec("PRAGMA foreign_keys=ON;");
        return connection;
    }
    errno = 0;
    const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                                   nullptr);
    const int errno_after = errno;
    Connection connection(raw);  // owns the handle even when opening failed
    if (rc != SQLITE_OK) throw_error(raw, rc, "open " + path.string(), errno_after);

    sqlite3_extended_result_codes(raw, 1);
    // The busy timeout first: switching to WAL needs a lock that another process opening the
    // same file at the same moment may hold.
    sqlite3_busy_timeout(raw, static_cast<int>(options.busy_timeout.count()));

    const std::string mode = switch_to_wal(connection, options.busy_timeout);
    // "memory" is what an in-memory database answers; anything else means WAL is unavailable
    // (for example a file system without shared memory), and concurrent workers would then
    // serialise badly or fail: refuse rather than run degraded.
    if (mode != "wal" && mode != "memory")
        throw SqliteError(SQLITE_ERROR, "could not switch to WAL journal mode (got '" + mode + "')",
                          "PRAGMA journal_mode=WAL");

    connection.exec("PRAGMA foreign_keys=ON; PRAGMA synchronous=NORMAL;");
    return connection;
}

Connection::Connection(Connection&& other) noexcept : db_(std::exchange(other.db_, nullptr)) {}

Connection& Connection::operator=(Connection&& other) noexcept {
    if (this != &other) {
        if (db_) sqlite3_close_v2(db_);
        db_ = std::exchange(other.db_, nullptr);
    }
    return *this;
}

Connection::~Connection() {
    // close_v2 defers the close until the last statement is finalised, so destruction order of
    // statements and connection does not matter.
    if (db_) sqlite3_close_v2(db_);
}

void Connection::exec(std::string_view sql) {
    const std::string text(sql);
    char* message = nullptr;
    errno = 0;
    const int rc = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &message);
    const int errno_after = errno;
    if (rc != SQLITE_OK) {
        const std::string what = message ? message : sqlite3_errstr(rc);
        sqlite3_free(message);
        throw SqliteError(rc, what, text, system_errno_of(db_, rc, errno_after));
    }
}

Statement Connection::prepare(std::string_view sql) { return Statement(*this, sql); }

int64_t Connection::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }

int Connection::changes() const { return sqlite3_changes(db_); }

bool Connection::in_transaction() const { return sqlite3_get_autocommit(db_) == 0; }

// ---- Statement --------------------------------------------------------------------------------

Statement::Statement(Connection& connection, std::string_view sql)
    : db_(connection.handle()), sql_(sql) {
    const char* tail = nullptr;
    errno = 0;
    const int rc = sqlite3_prepare_v2(db_, sql_.c_str(), static_cast<int>(sql_.size()), &stmt_,
                                      &tail);
    if (rc != SQLITE_OK) fail(rc, errno);
    // A second statement in the text would be silently ignored: treat it as a bug.
    for (; tail && *tail; ++tail)
        if (*tail != ' ' && *tail != '\n' && *tail != '\t' && *tail != ';')
            throw SqliteError(SQLITE_MISUSE, "more than one statement in prepare()", sql_);
}

Statement::Statement(Statement&& other) noexcept
    : db_(other.db_), stmt_(std::exchange(other.stmt_, nullptr)), sql_(std::move(other.sql_)) {}

Statement::~Statement() {
    if (stmt_) sqlite3_finalize(stmt_);
}

void Statement::fail(int code, int errno_after) const { throw_error(db_, code, sql_, errno_after); }

Statement& Statement::bind(int index, std::nullptr_t) {
    if (const int rc = sqlite3_bind_null(stmt_, index); rc != SQLITE_OK) fail(rc);
    return *this;
}

Statement& Statement::bind(int index, int64_t value) {
    if (const int rc = sqlite3_bind_int64(stmt_, index, value); rc != SQLITE_OK) fail(rc);
    return *this;
}

Statement& Statement::bind(int index, double value) {
    if (const int rc = sqlite3_bind_double(stmt_, index, value); rc != SQLITE_OK) fail(rc);
    return *this;
}

Statement& Statement::bind(int index, std::string_view value) {
    // SQLITE_TRANSIENT: SQLite copies the bytes, so the caller's buffer may go away.
    const int rc = sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT,
                                       SQLITE_UTF8);
    if (rc != SQLITE_OK) fail(rc);
    return *this;
}

int Statement::parameter_index(std::string_view name) const {
    const int index = sqlite3_bind_parameter_index(stmt_, std::string(name).c_str());
    if (index == 0)
        throw SqliteError(SQLITE_RANGE, "no parameter named " + std::string(name), sql_);
    return index;
}

bool Statement::step() {
    errno = 0;
    const int rc = sqlite3_step(stmt_);
    const int errno_after = errno;
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(rc, errno_after);
}

void Statement::run() {
    while (step()) {
    }
}

void Statement::reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
}

int Statement::column_count() const { return sqlite3_column_count(stmt_); }

std::string Statement::column_name(int column) const { return sqlite3_column_name(stmt_, column); }

bool Statement::is_null(int column) const { return column_type(column) == SQLITE_NULL; }

int Statement::column_type(int column) const { return sqlite3_column_type(stmt_, column); }

int64_t Statement::get_int64(int column) const { return sqlite3_column_int64(stmt_, column); }

double Statement::get_double(int column) const { return sqlite3_column_double(stmt_, column); }

std::string Statement::get_text(int column) const {
    const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    const int size = sqlite3_column_bytes(stmt_, column);  // after column_text, as documented
    return text ? std::string(text, static_cast<size_t>(size)) : std::string();
}

// ---- Transaction ------------------------------------------------------------------------------

Transaction::Transaction(Connection& connection, Mode mode) : connection_(connection) {
    connection_.exec(mode == Mode::immediate ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED");
}

Transaction::~Transaction() {
    // SQLite rolls back by itself after some errors (SQLITE_FULL, SQLITE_IOERR, ...); a second
    // ROLLBACK would then fail, so only roll back a transaction that is still open.
    if (open_ && connection_.in_transaction()) {
        try {
            connection_.exec("ROLLBACK");
        } catch (...) {
            // Nothing sensible to do in a destructor; the connection's close rolls back anyway.
        }
    }
}

void Transaction::commit() {
    connection_.exec("COMMIT");
    open_ = false;
}

}  // namespace silo::db
