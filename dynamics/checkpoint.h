#pragma once
// Checkpoint files: a run's full state as bytes, written atomically (temporary file, flush,
// fsync, rename) with a magic header, a format version and a CRC-32 checksum (zlib's; FNV-1a
// in version 3 files, still read), so that a file is either complete and valid or not taken.
// The directory keeps the newest two.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace fetalsim::dynamics {

/// Write `payload` as checkpoint number `index` in `dir`; removes all but the newest two.
/// Returns the path written. Throws std::runtime_error on I/O failure (naming the path).
std::filesystem::path writeCheckpoint(const std::filesystem::path& dir, std::uint64_t index,
                                      const std::string& payload);
/// The same, with the payload streamed into the file by `write_payload` (through a 1 MiB
/// buffer, checksummed as it goes): the payload is never whole in memory. The file is the same.
std::filesystem::path writeCheckpoint(const std::filesystem::path& dir, std::uint64_t index,
                                      const std::function<void(std::ostream&)>& write_payload);

/// The payload of the newest valid checkpoint in `dir` (invalid or partial files are skipped,
/// and why is appended to `problems`), or nothing if there is none. Only files named exactly
/// checkpoint_<number>.bin are checkpoints.
std::optional<std::string> readLatestCheckpoint(const std::filesystem::path& dir,
                                                std::filesystem::path* which = nullptr,
                                                std::vector<std::string>* problems = nullptr);

/// Reads and verifies one file; throws std::runtime_error naming the file and the problem.
std::string readCheckpoint(const std::filesystem::path& file);

std::uint64_t fnv1a64(const std::string& bytes);

/// fsync a file or a folder by name (a folder on a file system that cannot sync folders is
/// not an error); throws std::runtime_error naming it on failure.
void syncPath(const std::string& path);

}  // namespace fetalsim::dynamics
