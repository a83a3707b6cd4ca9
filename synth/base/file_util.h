// File access with the checks every reader needs: existence (exit 66), size
// known before allocating, atomic output (temp file + rename).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace synth {

namespace fs = std::filesystem;

/// Size of a regular file; throws Exit::no_input if missing, Exit::data if not a file.
uint64_t file_size_checked(const fs::path& path);

/// Read a whole file. Throws Exit::no_input when missing; refuses files over max_bytes.
std::vector<uint8_t> read_file_bytes(const fs::path& path, uint64_t max_bytes = uint64_t(8) << 30);
std::string read_file_text(const fs::path& path, uint64_t max_bytes = uint64_t(2) << 30);

/// Reject the junk that failed DCC exports leave behind (a tiny file, or a text
/// marker such as "DUMMIFILE - export failed") with a message naming `what`.
void reject_export_junk(const fs::path& path, const std::vector<uint8_t>& head, std::string_view what);

/// Writes to "<dir>/<stem>.tmp.<ext>" and renames over the target on commit();
/// destroyed without commit() it removes the temp file, so a reader never sees a
/// partial output.
class AtomicFile {
public:
    explicit AtomicFile(fs::path target);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const fs::path& temp_path() const { return m_temp; }
    const fs::path& target() const { return m_target; }
    /// Rename the temp file over the target (throws Exit::cant_create on failure).
    void commit();

private:
    fs::path m_target;
    fs::path m_temp;
    bool m_done = false;
    int m_slot = -1;  ///< entry in the signal-cleanup table
};

/// On SIGTERM, SIGINT or SIGHUP, remove the temp files of every AtomicFile
/// still open, then die of the signal as usual: an interrupted run leaves
/// neither partial outputs nor temp files. Call once from main.
void install_signal_cleanup();

/// Write bytes atomically (creating parent folders).
void write_file_atomic(const fs::path& path, std::string_view bytes);

/// The temp-file name AtomicFile uses for `target`.
fs::path temp_path_for(const fs::path& target);

}  // namespace synth
