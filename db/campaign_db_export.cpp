// Checks of the database file and of its contents, and the export of a table as CSV or JSON.
#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <utility>

#include "db/campaign_db.hpp"

namespace silo::db {

namespace fs = std::filesystem;

// ---- Checks and export ------------------------------------------------------------------------

bool CampaignDb::integrity_ok() {
    std::lock_guard lock(*mutex_);
    Statement integrity = connection_.prepare("PRAGMA integrity_check");
    // A healthy file answers one row, "ok"; a damaged one lists its problems instead.
    if (!integrity.step() || integrity.get<std::string>(0) != "ok" || integrity.step())
        return false;
    Statement foreign_keys = connection_.prepare("PRAGMA foreign_key_check");
    return !foreign_keys.step();  // any row is a dangling reference
}

std::vector<std::string> CampaignDb::integrity_problems(bool thorough, int limit) {
    std::lock_guard lock(*mutex_);
    std::vector<std::string> problems;
    // The limit is a constant of the call, never outside text.
    Statement check = connection_.prepare(std::string(thorough ? "PRAGMA integrity_check(" : "PRAGMA quick_check(") +
                                          std::to_string(std::max(1, limit)) + ")");
    while (check.step()) {
        std::string line = check.get<std::string>(0);
        if (line != "ok") problems.push_back(std::move(line));
    }
    if (thorough) {
        Statement foreign_keys = connection_.prepare("PRAGMA foreign_key_check");
        while (foreign_keys.step() && static_cast<int>(problems.size()) < limit)
            problems.push_back("dangling reference in table " + foreign_keys.get<std::string>(0) + " (row " +
                               std::to_string(foreign_keys.get<int64_t>(1)) + ") to " +
                               foreign_keys.get<std::string>(2));
    }
    return problems;
}

void check_database_file(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw std::runtime_error("'" + path.string() + "' does not exist");
    if (!fs::is_regular_file(path, ec))
        throw std::runtime_error("'" + path.string() + "' is not a regular file, so not a campaign database");
    const auto size = fs::file_size(path, ec);
    if (ec) throw std::runtime_error("'" + path.string() + "': " + ec.message());
    if (size == 0)
        throw std::runtime_error("'" + path.string() +
                                 "' is empty (0 bytes), not a campaign database; it is not re-created: restore it "
                                 "from a backup, or move it away and run `silo campaign init` again");
    std::ifstream in(path, std::ios::binary);
    char header[16] = {};
    in.read(header, sizeof header);
    static constexpr char kMagic[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f', 'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};
    if (!in || std::memcmp(header, kMagic, sizeof kMagic) != 0)
        throw std::runtime_error("'" + path.string() + "' is not an SQLite database (" + std::to_string(size) +
                                 " bytes of something else), so not a campaign database; it is left as it is");
}

std::vector<std::string> CampaignDb::exportable_tables() {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT name FROM sqlite_master WHERE type IN ('table', 'view') "
        "AND name NOT LIKE 'sqlite\\_%' ESCAPE '\\' ORDER BY type, name");
    std::vector<std::string> names;
    while (query.step()) names.push_back(query.get<std::string>(0));
    return names;
}

std::string csv_field(std::string_view text) {
    // A spreadsheet runs a cell that starts with '=', '+', '-' or '@' (or tab or CR, which it
    // skips before them) as a formula: such text is written as text, behind a single quote.
    const bool formula = !text.empty() && std::string_view("=+-@\t\r").find(text.front()) != std::string_view::npos;
    if (!formula && text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
    std::string quoted = formula ? "\"'" : "\"";
    for (char c : text) {
        if (c == '"') quoted += '"';
        quoted += c;
    }
    quoted += '"';
    return quoted;
}

namespace {

// Shortest text that reads back as the same double.
std::string format_real(double value) {
    char text[32];
    const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
    return ec == std::errc() ? std::string(text, end) : std::string("nan");
}

bool is_json_column(std::string_view name) {
    return name == "config" || name == "params" || name == "json";
}

// ordered_json keeps the columns in table order in the exported objects.
nlohmann::ordered_json cell_as_json(const Statement& row, int column) {
    switch (row.column_type(column)) {
        case SQLITE_NULL: return nullptr;
        case SQLITE_INTEGER: return row.get<int64_t>(column);
        case SQLITE_FLOAT: return row.get<double>(column);
        default: {
            const std::string text = row.get<std::string>(column);
            if (is_json_column(row.column_name(column))) {
                auto parsed = nlohmann::ordered_json::parse(text, nullptr, /*throw=*/false);
                if (!parsed.is_discarded()) return parsed;
            }
            return text;
        }
    }
}

std::string cell_as_csv(const Statement& row, int column) {
    switch (row.column_type(column)) {
        case SQLITE_NULL: return "";
        case SQLITE_INTEGER: return std::to_string(row.get<int64_t>(column));
        case SQLITE_FLOAT: return format_real(row.get<double>(column));
        default: return csv_field(row.get<std::string>(column));
    }
}

}  // namespace

void CampaignDb::export_table(std::string_view table, ExportFormat format, std::ostream& out) {
    std::lock_guard lock(*mutex_);
    // A table name cannot be a bound parameter, so it is checked against the schema first and
    // then quoted as an identifier.
    Statement lookup = connection_.prepare(
        "SELECT type FROM sqlite_master WHERE name = ?1 AND type IN ('table', 'view') "
        "AND name NOT LIKE 'sqlite\\_%' ESCAPE '\\'");
    lookup.bind_all(table);
    if (!lookup.step())
        throw std::invalid_argument("no table or view named '" + std::string(table) + "'");
    const bool is_view = lookup.get<std::string>(0) == "view";

    std::string identifier = "\"";
    for (char c : table) identifier += c == '"' ? std::string("\"\"") : std::string(1, c);
    identifier += '"';
    // Tables in insertion order; views carry their own ORDER BY.
    Statement rows = connection_.prepare("SELECT * FROM " + identifier +
                                         (is_view ? "" : " ORDER BY rowid"));
    const int columns = rows.column_count();

    if (format == ExportFormat::csv) {
        for (int c = 0; c < columns; ++c) out << (c ? "," : "") << csv_field(rows.column_name(c));
        out << '\n';
        while (rows.step()) {
            for (int c = 0; c < columns; ++c) out << (c ? "," : "") << cell_as_csv(rows, c);
            out << '\n';
        }
    } else {
        out << '[';
        bool first = true;
        while (rows.step()) {
            auto object = nlohmann::ordered_json::object();
            for (int c = 0; c < columns; ++c) object[rows.column_name(c)] = cell_as_json(rows, c);
            // Text from the database that is not UTF-8 is written with U+FFFD, not refused half-way.
            out << (first ? "\n" : ",\n") << object.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
            first = false;
        }
        out << (first ? "]\n" : "\n]\n");
    }
}

}  // namespace silo::db
