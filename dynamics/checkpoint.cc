#include "dynamics/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace fetalsim::dynamics {

namespace {
constexpr char kMagic[8] = {'F', 'S', 'C', 'K', 'P', 'T', '0', '1'};
// 2: the payload starts with the run's tag and time (Simulation::peek).
// 3: each sampler also saves its reducers' state (event run lengths, jerk's last acceleration).
constexpr std::uint32_t kVersion = 3;

std::string fileName(std::uint64_t index) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "checkpoint_%08llu.bin", static_cast<unsigned long long>(index));
  return buf;
}

std::vector<std::pair<std::uint64_t, std::filesystem::path>> listCheckpoints(
    const std::filesystem::path& dir) {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> out;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return out;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    // Exactly checkpoint_<digits>.bin: not a .tmp being written, not a copy such as .bin.bak.
    static const std::string head = "checkpoint_", tail = ".bin";
    if (n.size() <= head.size() + tail.size() || n.compare(0, head.size(), head) != 0 ||
        n.compare(n.size() - tail.size(), tail.size(), tail) != 0)
      continue;
    const std::string digits = n.substr(head.size(), n.size() - head.size() - tail.size());
    if (digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    out.emplace_back(std::stoull(digits), e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

void syncPath(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open " + path + " to sync it: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL) throw std::runtime_error("cannot sync " + path + ": " + std::strerror(err));
}

std::filesystem::path writeCheckpoint(const std::filesystem::path& dir, std::uint64_t index,
                                      const std::string& payload) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path final_path = dir / fileName(index);
  const std::filesystem::path tmp = dir / (fileName(index) + ".tmp");
  // Header, payload and checksum written in turn, straight from the payload (no second copy
  // of a checkpoint that can be tens of MB).
  const std::uint64_t size = payload.size(), hash = fnv1a64(payload);
  char header[sizeof kMagic + sizeof kVersion + sizeof size];
  std::memcpy(header, kMagic, sizeof kMagic);
  std::memcpy(header + sizeof kMagic, &kVersion, sizeof kVersion);
  std::memcpy(header + sizeof kMagic + sizeof kVersion, &size, sizeof size);

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write checkpoint " + tmp.string() + ": " + std::strerror(errno));
  auto writeAll = [&](const char* data, std::size_t n) {
    std::size_t done = 0;
    while (done < n) {
      const ssize_t w = ::write(fd, data + done, n - done);
      if (w < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot write checkpoint " + tmp.string() + ": " + std::strerror(err));
      }
      done += static_cast<std::size_t>(w);
    }
  };
  writeAll(header, sizeof header);
  writeAll(payload.data(), payload.size());
  writeAll(reinterpret_cast<const char*>(&hash), sizeof hash);
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot flush checkpoint " + tmp.string() + ": " + std::strerror(err));
  }
  std::filesystem::rename(tmp, final_path);
  syncPath(dir.string());  // the rename itself survives a power cut only once the folder is synced
  // Keep the newest two, so that a checkpoint being written never leaves none valid.
  auto all = listCheckpoints(dir);
  while (all.size() > 2) {
    std::error_code ec;
    std::filesystem::remove(all.front().second, ec);
    all.erase(all.begin());
  }
  return final_path;
}

std::string readCheckpoint(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open checkpoint " + file.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  const std::size_t header = sizeof kMagic + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (bytes.size() < header + sizeof(std::uint64_t) || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw std::runtime_error("checkpoint " + file.string() + " is not a fetalsim checkpoint");
  std::uint32_t version;
  std::uint64_t size, hash;
  std::memcpy(&version, bytes.data() + sizeof kMagic, sizeof version);
  std::memcpy(&size, bytes.data() + sizeof kMagic + sizeof version, sizeof size);
  if (version != kVersion)
    throw std::runtime_error("checkpoint " + file.string() + " has format version " +
                             std::to_string(version) + ", this build reads " + std::to_string(kVersion));
  if (bytes.size() != header + size + sizeof hash)
    throw std::runtime_error("checkpoint " + file.string() + " is truncated");
  std::string payload = bytes.substr(header, size);
  std::memcpy(&hash, bytes.data() + header + size, sizeof hash);
  if (hash != fnv1a64(payload)) throw std::runtime_error("checkpoint " + file.string() + " fails its checksum");
  return payload;
}

std::optional<std::string> readLatestCheckpoint(const std::filesystem::path& dir,
                                                std::filesystem::path* which, std::vector<std::string>* problems) {
  auto all = listCheckpoints(dir);
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    try {
      std::string p = readCheckpoint(it->second);
      if (which) *which = it->second;
      return p;
    } catch (const std::exception& e) {
      // a damaged newest file: fall back to the previous one
      if (problems) problems->push_back(e.what());
    }
  }
  return std::nullopt;
}

}  // namespace fetalsim::dynamics
