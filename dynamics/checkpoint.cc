#include "dynamics/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <ostream>
#include <streambuf>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <zlib.h>

namespace fetalsim::dynamics {

namespace {
constexpr char kMagic[8] = {'F', 'S', 'C', 'K', 'P', 'T', '0', '1'};
// 2: the payload starts with the run's tag and time (Simulation::peek).
// 3: each sampler also saves its reducers' state (event run lengths, jerk's last acceleration).
// 4: the checksum is zlib's CRC-32 of the payload (version 3's FNV-1a hashed a byte at a time:
//    110 ms of a 66 MB alive-fetus checkpoint); the payload is version 3's. Both are read.
constexpr std::uint32_t kVersion = 4;
constexpr std::uint32_t kOldestVersion = 3;

std::uint64_t crc32Of(std::uint64_t crc, const char* p, std::size_t n) {
  // crc32_z takes a size_t length: no 4 GiB limit.
  return ::crc32_z(static_cast<uLong>(crc), reinterpret_cast<const Bytef*>(p), n);
}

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

namespace {
// A stream buffer that writes to a file descriptor through a fixed buffer and keeps the
// CRC-32 and the count of every byte it passes: the payload goes straight to the file,
// never whole in memory. A failed write sets `error` (errno) and fails the stream.
class HashingFileBuf final : public std::streambuf {
 public:
  explicit HashingFileBuf(int fd) : fd_(fd), buf_(1 << 20) { setp(buf_.data(), buf_.data() + buf_.size()); }
  std::uint64_t hash() const { return hash_; }
  std::uint64_t bytes() const { return bytes_; }
  int error = 0;
  bool flushAll() { return drain() && error == 0; }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  bool drain() {
    const char* p = pbase();
    const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
    hash_ = crc32Of(hash_, p, n);
    std::size_t done = 0;
    while (done < n) {
      const ssize_t w = ::write(fd_, p + done, n - done);
      if (w < 0) {
        if (errno == EINTR) continue;
        error = errno;
        return false;
      }
      done += static_cast<std::size_t>(w);
    }
    bytes_ += n;
    setp(buf_.data(), buf_.data() + buf_.size());
    return true;
  }
  int fd_;
  std::vector<char> buf_;
  std::uint64_t hash_ = 0;  // crc32(0, nullptr, 0)
  std::uint64_t bytes_ = 0;
};
}  // namespace

std::filesystem::path writeCheckpoint(const std::filesystem::path& dir, std::uint64_t index,
                                      const std::function<void(std::ostream&)>& write_payload) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path final_path = dir / fileName(index);
  const std::filesystem::path tmp = dir / (fileName(index) + ".tmp");
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write checkpoint " + tmp.string() + ": " + std::strerror(errno));
  auto fail = [&](int err, const char* what) {
    ::close(fd);
    std::remove(tmp.c_str());
    throw std::runtime_error(std::string(what) + " checkpoint " + tmp.string() + ": " + std::strerror(err));
  };
  auto writeAll = [&](const char* data, std::size_t n) {
    std::size_t done = 0;
    while (done < n) {
      const ssize_t w = ::write(fd, data + done, n - done);
      if (w < 0) {
        if (errno == EINTR) continue;
        fail(errno, "cannot write");
      }
      done += static_cast<std::size_t>(w);
    }
  };
  // Header (the payload's size, patched in once known), the payload streamed, the checksum.
  char header[sizeof kMagic + sizeof kVersion + sizeof(std::uint64_t)] = {};
  std::memcpy(header, kMagic, sizeof kMagic);
  std::memcpy(header + sizeof kMagic, &kVersion, sizeof kVersion);
  writeAll(header, sizeof header);
  HashingFileBuf buf(fd);
  {
    std::ostream os(&buf);
    write_payload(os);
    os.flush();
    if (!buf.flushAll() || !os) fail(buf.error ? buf.error : EIO, "cannot write");
  }
  const std::uint64_t size = buf.bytes(), hash = buf.hash();
  writeAll(reinterpret_cast<const char*>(&hash), sizeof hash);
  if (::pwrite(fd, &size, sizeof size, static_cast<off_t>(sizeof kMagic + sizeof kVersion)) !=
      static_cast<ssize_t>(sizeof size))
    fail(errno, "cannot write");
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

std::filesystem::path writeCheckpoint(const std::filesystem::path& dir, std::uint64_t index,
                                      const std::string& payload) {
  return writeCheckpoint(dir, index, [&](std::ostream& os) { os.write(payload.data(), static_cast<std::streamsize>(payload.size())); });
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
  if (version < kOldestVersion || version > kVersion)
    throw std::runtime_error("checkpoint " + file.string() + " has format version " + std::to_string(version) +
                             ", this build reads " + std::to_string(kOldestVersion) + " to " + std::to_string(kVersion));
  if (bytes.size() != header + size + sizeof hash)
    throw std::runtime_error("checkpoint " + file.string() + " is truncated");
  std::string payload = bytes.substr(header, size);
  std::memcpy(&hash, bytes.data() + header + size, sizeof hash);
  const std::uint64_t expected = version >= 4 ? crc32Of(0, payload.data(), payload.size()) : fnv1a64(payload);
  if (hash != expected) throw std::runtime_error("checkpoint " + file.string() + " fails its checksum");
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
