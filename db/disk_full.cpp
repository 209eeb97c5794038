#include "db/disk_full.hpp"

#include <sqlite3.h>

#include <cerrno>

#include "db/sqlite.hpp"

namespace silo::db {

bool is_disk_full(std::string_view message) {
    for (const std::string_view sign :
         {"No space left on device", "Disk quota exceeded", "File too large", "database or disk is full"})
        if (message.find(sign) != std::string_view::npos) return true;
    return false;
}

bool is_disk_full(const std::exception& error) {
    if (const auto* sqlite = dynamic_cast<const SqliteError*>(&error)) {
        const int errno_value = sqlite->system_errno();
        if ((sqlite->code() & 0xff) == SQLITE_FULL) return true;
        if (errno_value == ENOSPC || errno_value == EDQUOT || errno_value == EFBIG) return true;
        if (sqlite->code() == SQLITE_IOERR_WRITE && errno_value == 0) return true;
    }
    return is_disk_full(std::string_view(error.what()));
}

}  // namespace silo::db
