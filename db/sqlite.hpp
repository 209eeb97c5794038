// A small RAII layer over the SQLite C API: a connection, prepared statements with bound
// parameters, and a transaction guard. Values never enter SQL text: every value goes through
// sqlite3_bind_*, so quoting bugs and injection cannot happen.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

struct sqlite3;
struct sqlite3_stmt;

namespace silo::db {

// Any SQLite failure. Carries the result code, SQLite's own message and the SQL that failed,
// so a log line says what went wrong and where; for an I/O error also the system's errno, which
// SQLite's "disk I/O error" leaves out: EFBIG and EDQUOT reach SQLite as SQLITE_IOERR_WRITE, and
// only the errno says that the disk was full.
class SqliteError : public std::runtime_error {
public:
    SqliteError(int code, std::string message, std::string sql, int system_errno = 0);

    int code() const { return code_; }  // extended result code (SQLITE_BUSY, ...)
    const std::string& sqlite_message() const { return message_; }
    const std::string& sql() const { return sql_; }
    int system_errno() const { return system_errno_; }  // 0: none known

private:
    int code_;
    std::string message_;
    std::string sql_;
    int system_errno_;
};

struct ConnectionOptions {
    // How long a writer waits for another process's write lock before SQLITE_BUSY. Writers
    // hold the lock for milliseconds; 10 s only runs out if something is badly wrong.
    std::chrono::milliseconds busy_timeout{10'000};
    // Opened for reading only (a campaign on a read-only mount, or of another user): no WAL
    // switch, no writes; without a -wal file beside it the file is opened as immutable, since
    // SQLite could not create the -shm file that WAL readers otherwise need.
    bool read_only = false;
};

class Statement;

class Connection {
public:
    // Opens (creating if needed) with WAL journal, the busy timeout, foreign keys on and
    // synchronous=NORMAL (in WAL mode this survives process crashes without loss; a power cut
    // may lose the last commits but never corrupts the file).
    static Connection open(const std::filesystem::path& path,
                           const ConnectionOptions& options = {});

    Connection(Connection&& other) noexcept;
    Connection& operator=(Connection&& other) noexcept;
    Connection(const Connection&) = delete;
    Connection& operator=(const Connection&) = delete;
    ~Connection();

    // Runs SQL without parameters, possibly several statements (schema, pragmas).
    void exec(std::string_view sql);
    Statement prepare(std::string_view sql);

    int64_t last_insert_rowid() const;
    int changes() const;  // rows changed by the last INSERT/UPDATE/DELETE
    bool in_transaction() const;
    sqlite3* handle() const { return db_; }

private:
    explicit Connection(sqlite3* db) : db_(db) {}
    sqlite3* db_ = nullptr;
};

class Statement {
public:
    Statement(Connection& connection, std::string_view sql);
    Statement(Statement&& other) noexcept;
    Statement& operator=(Statement&&) = delete;
    Statement(const Statement&) = delete;
    Statement& operator=(const Statement&) = delete;
    ~Statement();

    // Parameters are 1-based positions ("?") or names (":name").
    Statement& bind(int index, std::nullptr_t);
    Statement& bind(int index, int64_t value);
    Statement& bind(int index, int value) { return bind(index, static_cast<int64_t>(value)); }
    Statement& bind(int index, double value);
    Statement& bind(int index, std::string_view value);
    Statement& bind(int index, const std::string& value) {
        return bind(index, std::string_view(value));
    }
    Statement& bind(int index, const char* value) { return bind(index, std::string_view(value)); }
    template <typename T>
    Statement& bind(int index, const std::optional<T>& value) {
        return value ? bind(index, *value) : bind(index, nullptr);
    }
    template <typename T>
    Statement& bind(std::string_view name, const T& value) {
        return bind(parameter_index(name), value);
    }
    // Binds its arguments to ?1, ?2, ...
    template <typename... Args>
    Statement& bind_all(const Args&... args) {
        int index = 1;
        (bind(index++, args), ...);
        return *this;
    }

    // Advances to the next row; false when the statement is done.
    bool step();
    // Runs the statement to completion, ignoring any rows (INSERT, UPDATE, ...).
    void run();
    void reset();  // to run again with new bindings

    int column_count() const;
    std::string column_name(int column) const;
    bool is_null(int column) const;
    int column_type(int column) const;  // SQLITE_INTEGER, SQLITE_FLOAT, SQLITE_TEXT, ...

    // Reads column `column` (0-based) of the current row as int64_t, double, std::string or
    // std::optional of those (NULL gives nullopt).
    template <typename T>
    T get(int column) const {
        if constexpr (is_optional<T>::value) {
            if (is_null(column)) return std::nullopt;
            return get<typename T::value_type>(column);
        } else if constexpr (std::is_same_v<T, std::string>) {
            return get_text(column);
        } else if constexpr (std::is_same_v<T, double>) {
            return get_double(column);
        } else {
            static_assert(std::is_integral_v<T>, "unsupported column type");
            return static_cast<T>(get_int64(column));
        }
    }

    const std::string& sql() const { return sql_; }

private:
    template <typename T> struct is_optional : std::false_type {};
    template <typename T> struct is_optional<std::optional<T>> : std::true_type {};

    int parameter_index(std::string_view name) const;
    int64_t get_int64(int column) const;
    double get_double(int column) const;
    std::string get_text(int column) const;
    // errno_after: errno as the failed call left it (SqliteError::system_errno).
    [[noreturn]] void fail(int code, int errno_after = 0) const;

    sqlite3* db_;
    sqlite3_stmt* stmt_ = nullptr;
    std::string sql_;
};

// Scope guard for a transaction: rolls back in its destructor unless commit() was called, so an
// exception anywhere inside leaves the database as it was.
class Transaction {
public:
    enum class Mode {
        // Takes the write lock at BEGIN. Every transaction that writes must use it: a deferred
        // transaction that reads and then writes can fail with SQLITE_BUSY without waiting
        // (another writer committed after its read snapshot), which the busy timeout cannot fix.
        immediate,
        deferred,  // read-only work: a consistent snapshot, no lock taken
    };

    explicit Transaction(Connection& connection, Mode mode = Mode::immediate);
    Transaction(const Transaction&) = delete;
    Transaction& operator=(const Transaction&) = delete;
    ~Transaction();

    void commit();

private:
    Connection& connection_;
    bool open_ = true;
};

}  // namespace silo::db
