#include "campaign/slurm_notes.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ostream>
#include <stdexcept>
#include <string_view>

#include <nlohmann/json.hpp>

#include "campaign/format.hpp"
#include "campaign/slurm.hpp"
#include "campaign/slurm_internal.hpp"
#include "engine/core/json_input.hpp"
#include "engine/core/names.hpp"

namespace silo::campaign::slurm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The kinds of event the worker writes, those of prepare_resume (resume_state.hpp).
constexpr const char* kKinds[] = {"resume_failed", "resume_fallback"};
constexpr std::size_t kMaxWorkerLength = 200;

// The bytes of the UTF-8 character that starts with `lead`.
std::size_t utf8_length(unsigned char lead) {
    if (lead < 0xc0) return 1;
    if (lead < 0xe0) return 2;
    return lead < 0xf0 ? 3 : 4;
}

// `text` (valid UTF-8: the JSON parser checked it) without control characters, C0, DEL and C1
// (ESC, and so every ANSI sequence, among them); tab and line breaks become blanks. At most
// `max_length` bytes, cut between characters.
std::string without_control_characters(const std::string& text, std::size_t max_length) {
    std::string out;
    for (std::size_t k = 0; k < text.size();) {
        const auto lead = static_cast<unsigned char>(text[k]);
        const std::size_t length = std::min(utf8_length(lead), text.size() - k);
        std::string_view character(text.data() + k, length);
        k += length;
        const bool c1 = lead == 0xc2 && length == 2 && static_cast<unsigned char>(character[1]) < 0xa0;
        if (lead == '\t' || lead == '\n' || lead == '\r')
            character = " ";
        else if (lead < 0x20 || lead == 0x7f || c1)
            continue;
        if (out.size() + character.size() > max_length) break;
        out += character;
    }
    return out;
}

// The file's bytes: a plain file, not a link (O_NOFOLLOW) nor a FIFO (which would block), of at
// most kMaxNotesFileBytes.
std::string read_notes_file(const fs::path& file) {
    const int fd = ::open(file.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        throw std::invalid_argument(errno == ELOOP ? std::string("is a symbolic link")
                                                   : "cannot be read (" + std::string(std::strerror(errno)) + ")");
    struct stat st {};
    std::string text;
    try {
        if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) throw std::invalid_argument("is not a plain file");
        if (static_cast<std::size_t>(st.st_size) > kMaxNotesFileBytes)
            throw std::invalid_argument("holds " + std::to_string(st.st_size) + " bytes, more than the " +
                                        std::to_string(kMaxNotesFileBytes) + " a worker writes");
        text.resize(kMaxNotesFileBytes + 1);
        std::size_t got = 0;
        for (ssize_t n; got < text.size() && (n = ::read(fd, text.data() + got, text.size() - got)) != 0;) {
            if (n < 0) throw std::invalid_argument("cannot be read (" + std::string(std::strerror(errno)) + ")");
            got += static_cast<std::size_t>(n);
        }
        if (got > kMaxNotesFileBytes)
            throw std::invalid_argument("grew past " + std::to_string(kMaxNotesFileBytes) + " bytes");
        text.resize(got);
    } catch (...) {
        ::close(fd);
        throw;
    }
    ::close(fd);
    return text;
}

std::string string_field(const json& note, const char* key, std::size_t index) {
    if (!note.contains(key) || !note[key].is_string())
        throw std::invalid_argument("note " + std::to_string(index) + " has no text '" + key + "'");
    return note[key].get<std::string>();
}

db::Event event_of(const json& note, std::size_t index, const std::string& task_id) {
    if (!note.is_object() || note.size() != 4)
        throw std::invalid_argument("note " + std::to_string(index) + " is not an object of at, worker, kind, message");
    db::Event e;
    e.task_id = task_id;
    e.kind = string_field(note, "kind", index);
    bool known = false;
    for (const char* kind : kKinds) known = known || e.kind == kind;
    if (!known)
        throw std::invalid_argument("note " + std::to_string(index) + " is of kind '" + printable(e.kind, 40) +
                                    "' (a worker writes resume_failed and resume_fallback)");
    const std::string at = string_field(note, "at", index);
    try {
        e.at = db::from_iso8601(at.substr(0, 40));
    } catch (const std::invalid_argument&) {
        throw std::invalid_argument("note " + std::to_string(index) + " has the time '" + printable(at, 40) +
                                    "' (expected ISO 8601 UTC)");
    }
    e.worker = without_control_characters(string_field(note, "worker", index), kMaxWorkerLength);
    e.message = without_control_characters(string_field(note, "message", index), kMaxNoteLength);
    return e;
}

fs::path notes_file(const fs::path& task_dir) { return task_dir / "slurm_notes.json"; }
// Where sync reads them from (renamed first, so that a worker writing meanwhile loses nothing).
fs::path notes_being_synced(const fs::path& task_dir) { return task_dir / "slurm_notes.syncing.json"; }

// One file's notes into the database, then the file removed; refused, a line and an event.
void import_file(db::CampaignDb& db, const fs::path& file, const std::string& task_id, std::ostream& out) {
    std::vector<db::Event> events;
    try {
        events = read_worker_notes(file, task_id);
    } catch (const std::invalid_argument& e) {
        const std::string why = "tasks/" + task_id + "/slurm_notes.json " + e.what() + "; its notes were not imported";
        out << "refused: " << printable(why, 400) << "\n";
        db.log_event("slurm_notes_refused", why, task_id);
        std::error_code ignored;
        fs::remove(file, ignored);
        return;
    }
    db.import_events(events);
    std::error_code ignored;
    fs::remove(file, ignored);
}

}  // namespace

std::vector<db::Event> read_worker_notes(const fs::path& file, const std::string& task_id) {
    const std::string text = read_notes_file(file);
    json notes;
    try {
        notes = parse_json_strictly(text);
    } catch (const std::exception& e) {
        throw std::invalid_argument("is not JSON (" + printable(e.what(), 200) + ")");
    }
    if (!notes.is_object() || notes.size() != 1 || !notes.contains("notes") || !notes["notes"].is_array())
        throw std::invalid_argument("is not an object {\"notes\": [...]}");
    if (notes["notes"].size() > kMaxNotes)
        throw std::invalid_argument("holds " + std::to_string(notes["notes"].size()) + " notes, at most " +
                                    std::to_string(kMaxNotes) + " are read");
    std::vector<db::Event> events;
    for (std::size_t k = 0; k < notes["notes"].size(); ++k) events.push_back(event_of(notes["notes"][k], k, task_id));
    return events;
}

void add_worker_note(const fs::path& task_dir, const std::string& worker, const WorkerNote& note) {
    json notes = {{"notes", json::array()}};
    try {
        for (const db::Event& e : read_worker_notes(notes_file(task_dir), "")) {
            if (notes["notes"].size() + 1 >= kMaxNotes) break;
            notes["notes"].push_back(
                {{"at", db::to_iso8601(e.at)}, {"worker", *e.worker}, {"kind", e.kind}, {"message", e.message}});
        }
    } catch (const std::invalid_argument&) {
        // None yet (or none that reads): this note starts the file.
    }
    notes["notes"].push_back({{"at", utc_now()},
                              {"worker", without_control_characters(worker, kMaxWorkerLength)},
                              {"kind", note.kind},
                              {"message", without_control_characters(note.message, kMaxNoteLength)}});
    // A child's last line may hold invalid UTF-8: written as U+FFFD, not refused.
    write_atomically(notes_file(task_dir), notes.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
}

void import_worker_notes(db::CampaignDb& db, const fs::path& task_dir, const std::string& task_id, std::ostream& out) {
    const fs::path syncing = notes_being_synced(task_dir);
    std::error_code ec;
    // Left by a sync that could not finish (a full disk): its notes first.
    if (fs::symlink_status(syncing, ec).type() != fs::file_type::not_found && !ec)
        import_file(db, syncing, task_id, out);
    if (fs::symlink_status(notes_file(task_dir), ec).type() == fs::file_type::not_found || ec) return;
    fs::rename(notes_file(task_dir), syncing);
    import_file(db, syncing, task_id, out);
}

}  // namespace silo::campaign::slurm
