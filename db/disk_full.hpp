// Whether a failure was a write that found no space: the one rule by which `silo campaign run`
// pauses (exit 3, no attempt charged) instead of failing a task, and the campaign commands end
// with exit 3 instead of calling their input bad (docs/security.md, rule 5).
#pragma once

#include <exception>
#include <string_view>

namespace silo::db {

// The system's or SQLite's words for it in a message: ENOSPC ("No space left on device"), EDQUOT
// ("Disk quota exceeded"), EFBIG ("File too large": a file-size limit, `ulimit -f`) and
// SQLITE_FULL ("database or disk is full"). For text that is all that is left of a failure:
// a child's last line, a reason recorded before.
bool is_disk_full(std::string_view message);

// An exception: an SqliteError by its codes (SQLITE_FULL; an I/O error whose errno is ENOSPC,
// EDQUOT or EFBIG; a write that failed for no reason the system gave, SQLITE_IOERR_WRITE alone,
// since no retry succeeds before someone acts either), any other by its message.
bool is_disk_full(const std::exception& error);

}  // namespace silo::db
