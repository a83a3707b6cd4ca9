// Output under farm faults (full disks, file-size limits, killed processes):
// durable atomic writes and the clean-up of temp files their writers left.
// Kept apart from file_util.h, which nearly every file includes.
#pragma once

#include <filesystem>
#include <string_view>

namespace synth {

// install_signal_cleanup (file_util.h) also ignores SIGXFSZ: a write past
// `ulimit -f` then fails with EFBIG and is reported like a full disk.

/// write_file_atomic plus an fsync before the rename, so that after a crash the
/// name never points at missing data. A failed write (ENOSPC, EFBIG past
/// `ulimit -f`, EDQUOT, EIO) is Exit::io naming `path` and the reason, and
/// leaves no file behind. (write_file_atomic reports the same way.)
void write_file_durable(const std::filesystem::path& path, std::string_view bytes);

/// Whether a process of that id runs on this machine.
bool process_alive(long pid);
/// The process id in a temp file's name (temp_path_for), or -1 if it is not one.
long temp_file_owner(const std::filesystem::path& path);
/// Remove the temp files in `dir` (not recursive) whose process has died, as a
/// SIGKILL or a crash leaves them. Returns how many were removed.
int remove_stale_temp_files(const std::filesystem::path& dir);

}  // namespace synth
