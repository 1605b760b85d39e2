#include "scenarios/results_journal.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <limits>
#include <cstdlib>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "dynamics/checkpoint.h"  // fnv1a64, syncPath

namespace fetalsim::scenarios {

using dynamics::syncPath;

namespace {

constexpr std::uint64_t kPage = 4096;  // overwrites are held and journalled by page
constexpr char kMagic[8] = {'F', 'S', 'J', 'R', 'N', 'L', '0', '1'};

std::string g_driver_error;

void setError(const std::string& what, const std::string& file, int err) {
  g_driver_error = what + " " + file + ": " + std::strerror(err);
}

// ---- fault injection (testing aids) ----
struct Faults {
  long long kill_at = 0;      // the k-th write event is killed (0: never)
  long long enospc_after = -1;  // byte budget (-1: none)
  long long events = 0, bytes = 0;
  Faults() {
    if (const char* k = std::getenv("FETALSIM_FAULT_KILL_AT_WRITE")) kill_at = std::atoll(k);
    if (const char* n = std::getenv("FETALSIM_FAULT_ENOSPC_AFTER")) enospc_after = std::atoll(n);
  }
};
Faults& faults() {
  static Faults f;
  return f;
}

// pwrite all of [buf, buf+size) at off, with the testing faults applied. Returns false with
// errno set on failure.
bool writeAll(int fd, const void* buf, std::size_t size, std::uint64_t off) {
  Faults& f = faults();
  ++f.events;
  std::size_t allowed = size;
  bool full = false;
  if (f.enospc_after >= 0 && f.bytes + static_cast<long long>(size) > f.enospc_after) {
    allowed = static_cast<std::size_t>(std::max(0LL, f.enospc_after - f.bytes));
    full = true;
  }
  if (f.kill_at > 0 && f.events == f.kill_at) {
    if (f.kill_at % 2 == 1) {
      const std::size_t half = size / 2;
      if (half > 0 && ::pwrite(fd, buf, half, static_cast<off_t>(off)) < 0) {
      }
    }
    ::kill(::getpid(), SIGKILL);
  }
  const char* p = static_cast<const char*>(buf);
  std::size_t done = 0;
  while (done < allowed) {
    const ssize_t w = ::pwrite(fd, p + done, allowed - done, static_cast<off_t>(off + done));
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(w);
  }
  f.bytes += static_cast<long long>(done);
  if (full) {
    errno = ENOSPC;
    return false;
  }
  return true;
}

bool readAll(int fd, void* buf, std::size_t size, std::uint64_t off) {
  char* p = static_cast<char*>(buf);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t r = ::pread(fd, p + done, size - done, static_cast<off_t>(off + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (r == 0) {  // past the end: zeros, as HDF5's sec2 driver
      std::memset(p + done, 0, size - done);
      return true;
    }
    done += static_cast<std::size_t>(r);
  }
  return true;
}

std::uint64_t fileSize(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return 0;
  return static_cast<std::uint64_t>(st.st_size);
}

std::string parentDir(const std::string& path) {
  std::filesystem::path p = std::filesystem::path(path).parent_path();
  return p.empty() ? "." : p.string();
}

std::string encodeU64(std::uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), sizeof v); }
// Adds the time of its scope to `*sum`.
struct Timer {
  double* sum;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  explicit Timer(double* s) : sum(s) {}
  ~Timer() { *sum += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
};

std::uint64_t decodeU64(const char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// ---- the HDF5 file driver ----
struct DriverInfo {
  FileJournal* journal;
};

struct JFile {
  H5FD_t pub;  // first: HDF5 casts
  int fd;
  haddr_t eoa, eof;
  dev_t device;
  ino_t inode;
  bool writable;
  FileJournal* journal;
  char name[4096];
};

JFile* J(H5FD_t* f) { return reinterpret_cast<JFile*>(f); }
const JFile* J(const H5FD_t* f) { return reinterpret_cast<const JFile*>(f); }

void* faplGet(H5FD_t* f) {
  auto* info = static_cast<DriverInfo*>(std::malloc(sizeof(DriverInfo)));
  if (info) info->journal = J(f)->journal;
  return info;
}
void* faplCopy(const void* old) {
  auto* info = static_cast<DriverInfo*>(std::malloc(sizeof(DriverInfo)));
  if (info) std::memcpy(info, old, sizeof(DriverInfo));
  return info;
}
herr_t faplFree(void* p) {
  std::free(p);
  return 0;
}

H5FD_t* drvOpen(const char* name, unsigned flags, hid_t fapl, haddr_t maxaddr) {
  if (!name || !*name || maxaddr == 0 || maxaddr == HADDR_UNDEF) return nullptr;
  const auto* info = static_cast<const DriverInfo*>(H5Pget_driver_info(fapl));
  if (!info || !info->journal) return nullptr;
  const bool writable = (flags & H5F_ACC_RDWR) != 0;
  if (writable && !info->journal->active()) {
    g_driver_error = std::string("results file ") + name + " opened for writing without a journal";
    return nullptr;
  }
  int o = writable ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_TRUNC) o |= O_TRUNC;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  const int fd = ::open(name, o | O_CLOEXEC, 0666);
  if (fd < 0) {
    setError("cannot open", name, errno);
    return nullptr;
  }
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    setError("cannot stat", name, errno);
    ::close(fd);
    return nullptr;
  }
  auto* f = static_cast<JFile*>(std::calloc(1, sizeof(JFile)));
  if (!f) {
    ::close(fd);
    return nullptr;
  }
  f->fd = fd;
  f->eof = static_cast<haddr_t>(st.st_size);
  f->eoa = 0;
  f->device = st.st_dev;
  f->inode = st.st_ino;
  f->writable = writable;
  f->journal = info->journal;
  std::strncpy(f->name, name, sizeof f->name - 1);
  return &f->pub;
}

herr_t drvClose(H5FD_t* file) {
  JFile* f = J(file);
  herr_t rc = 0;
  if (f->writable && f->journal->active() && !f->journal->failed() && !f->journal->settle(f->fd, f->eof))
    f->journal->setFailed();  // not reported to HDF5: see drvWrite
  if (f->writable && !f->journal->failed() && ::fsync(f->fd) != 0) {
    setError("cannot sync", f->name, errno);
    rc = -1;
  }
  if (::close(f->fd) != 0 && rc == 0) {
    setError("cannot close", f->name, errno);
    rc = -1;
  }
  std::free(f);
  return rc;
}

int drvCmp(const H5FD_t* a, const H5FD_t* b) {
  const JFile *x = J(a), *y = J(b);
  if (x->device != y->device) return x->device < y->device ? -1 : 1;
  if (x->inode != y->inode) return x->inode < y->inode ? -1 : 1;
  return 0;
}

herr_t drvQuery(const H5FD_t*, unsigned long* flags) {
  if (flags)
    *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
             H5FD_FEAT_AGGREGATE_SMALLDATA | H5FD_FEAT_POSIX_COMPAT_HANDLE;
  return 0;
}

haddr_t drvGetEoa(const H5FD_t* f, H5FD_mem_t) { return J(f)->eoa; }
herr_t drvSetEoa(H5FD_t* f, H5FD_mem_t, haddr_t addr) {
  J(f)->eoa = addr;
  return 0;
}
haddr_t drvGetEof(const H5FD_t* f, H5FD_mem_t) { return J(f)->eof; }
herr_t drvGetHandle(H5FD_t* f, hid_t, void** handle) {
  *handle = &J(f)->fd;
  return 0;
}

herr_t drvRead(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
  JFile* f = J(file);
  const bool ok = f->writable && f->journal->active() ? f->journal->read(f->fd, addr, size, buf)
                                                      : readAll(f->fd, buf, size, addr);
  if (!ok) {
    setError("cannot read", f->name, errno);
    return -1;
  }
  return 0;
}

herr_t drvWrite(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
  JFile* f = J(file);
  if (!f->writable || !f->journal->active()) {
    g_driver_error = std::string("write to ") + f->name + " outside a journalled modification";
    return -1;
  }
  // A failed write is not reported to HDF5: HDF5 1.10 cannot release a file whose close
  // failed (it closes it again at exit, on freed memory). The journal records the failure,
  // the driver discards every later write of this modification, and the sink rolls the file
  // back after closing it.
  if (f->journal->failed()) return 0;
  if (!f->journal->write(f->fd, addr, size, buf)) {
    f->journal->setFailed();
    return 0;
  }
  if (addr + size > f->eof) f->eof = addr + size;
  return 0;
}

herr_t drvTruncate(H5FD_t* file, hid_t, hbool_t) {
  JFile* f = J(file);
  if (f->eoa == f->eof) return 0;
  if (!f->writable || !f->journal->active()) {
    g_driver_error = std::string("truncation of ") + f->name + " outside a journalled modification";
    return -1;
  }
  if (f->journal->failed()) return 0;  // discarded: the file is rolled back
  // The overwrites held in memory, and the bytes the truncation drops, are journalled first.
  if (!f->journal->settle(f->fd, std::min(f->eoa, f->eof))) {
    f->journal->setFailed();  // not reported to HDF5: see drvWrite
    return 0;
  }
  if (::ftruncate(f->fd, static_cast<off_t>(f->eoa)) != 0) {
    setError("cannot resize", f->name, errno);
    f->journal->setFailed();
    return 0;
  }
  f->eof = f->eoa;
  return 0;
}

const H5FD_class_t* driverClass() {
  static H5FD_class_t cls = [] {
    H5FD_class_t c;
    std::memset(&c, 0, sizeof c);
    c.name = "fetalsim_journal";
    c.maxaddr = static_cast<haddr_t>(std::numeric_limits<off_t>::max());
    c.fc_degree = H5F_CLOSE_WEAK;
    c.fapl_size = sizeof(DriverInfo);
    c.fapl_get = faplGet;
    c.fapl_copy = faplCopy;
    c.fapl_free = faplFree;
    c.open = drvOpen;
    c.close = drvClose;
    c.cmp = drvCmp;
    c.query = drvQuery;
    c.get_eoa = drvGetEoa;
    c.set_eoa = drvSetEoa;
    c.get_eof = drvGetEof;
    c.get_handle = drvGetHandle;
    c.read = drvRead;
    c.write = drvWrite;
    c.truncate = drvTruncate;
    for (auto& m : c.fl_map) m = H5FD_MEM_DEFAULT;  // one free list: H5FD_FLMAP_SINGLE
    return c;
  }();
  return &cls;
}

hid_t driverId() {
  static hid_t id = H5FDregister(driverClass());
  if (id < 0) throw std::runtime_error("cannot register fetalsim's HDF5 file driver");
  return id;
}

}  // namespace

std::string takeDriverError() {
  std::string e;
  e.swap(g_driver_error);
  return e;
}


FileJournal::FileJournal(std::string path) : path_(std::move(path)) {}

FileJournal::~FileJournal() {
  if (jfd_ >= 0) ::close(jfd_);
}

hid_t FileJournal::fileAccess() {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0) throw std::runtime_error(path_ + ": HDF5 H5Pcreate failed");
  DriverInfo info{this};
  if (H5Pset_driver(fapl, driverId(), &info) < 0) {
    H5Pclose(fapl);
    throw std::runtime_error(path_ + ": cannot select fetalsim's HDF5 file driver");
  }
  return fapl;
}

bool FileJournal::recover() {
  const std::string jp = journalPath();
  std::error_code ec;
  if (!std::filesystem::exists(jp, ec)) return false;
  if (!std::filesystem::exists(path_, ec)) {
    // A journal without its file: the file was removed on purpose (a run restarted from
    // t = 0 removes results.h5, then its journal), so there is nothing to restore. Replaying
    // the records into a new empty file would leave a file of the old size with only the
    // journalled pages in it (not an HDF5 file: cli.kill_resume_fixed_point found it).
    if (std::remove(jp.c_str()) != 0)
      throw std::runtime_error("cannot remove the journal " + jp + ": " + std::strerror(errno));
    syncPath(parentDir(path_));
    return true;
  }
  const int jfd = ::open(jp.c_str(), O_RDONLY | O_CLOEXEC);
  if (jfd < 0) throw std::runtime_error("cannot read the journal " + jp + ": " + std::strerror(errno));
  std::string bytes;
  {
    char buf[1 << 16];
    for (;;) {
      const ssize_t r = ::read(jfd, buf, sizeof buf);
      if (r < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(jfd);
        throw std::runtime_error("cannot read the journal " + jp + ": " + std::strerror(err));
      }
      if (r == 0) break;
      bytes.append(buf, static_cast<std::size_t>(r));
    }
  }
  ::close(jfd);
  // Header: magic, size of the file at begin(), checksum of both. A torn header means no
  // write had started (begin() syncs it before returning): nothing to undo.
  const std::size_t header = sizeof kMagic + 16;
  if (bytes.size() >= header && std::memcmp(bytes.data(), kMagic, sizeof kMagic) == 0 &&
      decodeU64(bytes.data() + sizeof kMagic + 8) ==
          dynamics::fnv1a64(bytes.substr(0, sizeof kMagic + 8))) {
    const std::uint64_t orig = decodeU64(bytes.data() + sizeof kMagic);
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) throw std::runtime_error("cannot restore " + path_ + ": " + std::strerror(errno));
    std::size_t at = header;
    bool ok = true;
    // Records: address, length, the old bytes, a checksum of all three. Stop at the first
    // torn one: its write never reached the file.
    while (ok && at + 16 <= bytes.size()) {
      const std::uint64_t addr = decodeU64(bytes.data() + at), len = decodeU64(bytes.data() + at + 8);
      if (len > bytes.size() || at + 16 + len + 8 > bytes.size()) break;
      if (decodeU64(bytes.data() + at + 16 + len) != dynamics::fnv1a64(bytes.substr(at, 16 + len))) break;
      std::size_t done = 0;
      while (done < len) {
        const ssize_t w = ::pwrite(fd, bytes.data() + at + 16 + done, len - done,
                                   static_cast<off_t>(addr + done));
        if (w < 0) {
          if (errno == EINTR) continue;
          ok = false;
          break;
        }
        done += static_cast<std::size_t>(w);
      }
      at += 16 + len + 8;
    }
    if (!ok || ::ftruncate(fd, static_cast<off_t>(orig)) != 0 || ::fsync(fd) != 0) {
      const int err = errno;
      ::close(fd);
      throw std::runtime_error("cannot restore " + path_ + " from its journal: " + std::strerror(err));
    }
    ::close(fd);
  }
  if (std::remove(jp.c_str()) != 0)
    throw std::runtime_error("cannot remove the journal " + jp + ": " + std::strerror(errno));
  syncPath(parentDir(path_));
  return true;
}

void FileJournal::begin() {
  if (jfd_ >= 0) throw std::logic_error("FileJournal::begin: a modification is active");
  Timer timer(&stats_.seconds);
  ++stats_.modifications;
  stats_.syncs += 2;
  recover();
  orig_size_ = fileSize(path_);
  pages_.clear();
  journalled_.clear();
  failed_ = false;
  g_driver_error.clear();
  const std::string jp = journalPath();
  jfd_ = ::open(jp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (jfd_ < 0) throw std::runtime_error("cannot create the journal " + jp + ": " + std::strerror(errno));
  std::string head(kMagic, sizeof kMagic);
  head += encodeU64(orig_size_);
  head += encodeU64(dynamics::fnv1a64(head));
  journal_end_ = 0;
  if (!writeAll(jfd_, head.data(), head.size(), 0) || ::fsync(jfd_) != 0) {
    const int err = errno;
    ::close(jfd_);
    jfd_ = -1;
    std::remove(jp.c_str());
    throw std::runtime_error("cannot write the journal " + jp + ": " + std::strerror(err));
  }
  journal_end_ = head.size();
  syncPath(parentDir(path_));
}

bool FileJournal::appendRecord(std::uint64_t addr, const std::string& old) {
  std::string rec = encodeU64(addr) + encodeU64(old.size()) + old;
  rec += encodeU64(dynamics::fnv1a64(rec));
  if (!writeAll(jfd_, rec.data(), rec.size(), journal_end_)) {
    setError("cannot write the journal", journalPath(), errno);
    return false;
  }
  journal_end_ += rec.size();
  ++stats_.records;
  stats_.bytes += old.size();
  return true;
}

bool FileJournal::write(int fd, std::uint64_t addr, std::size_t size, const void* buf) {
  if (jfd_ < 0) return false;
  const char* src = static_cast<const char*>(buf);
  // Bytes past the file's size at begin() go straight to the file: undone by truncation.
  const std::uint64_t split = std::clamp<std::uint64_t>(orig_size_, addr, addr + size);
  if (split < addr + size && !writeAll(fd, src + (split - addr), addr + size - split, split)) {
    setError("cannot write", path_, errno);
    return false;
  }
  // Bytes of the old file: into its pages in memory, each page read once.
  Timer timer(&stats_.seconds);
  for (std::uint64_t a = addr; a < split;) {
    const std::uint64_t page = a / kPage, start = page * kPage;
    const std::uint64_t end = std::min<std::uint64_t>(start + kPage, orig_size_);
    auto it = pages_.find(page);
    if (it == pages_.end()) {
      std::string old(end - start, '\0');
      if (!readAll(fd, old.data(), old.size(), start)) {
        setError("cannot read", path_, errno);
        return false;
      }
      it = pages_.emplace(page, Page{old, old}).first;
    }
    const std::uint64_t stop = std::min(end, split);
    std::memcpy(it->second.now.data() + (a - start), src + (a - addr), stop - a);
    a = stop;
  }
  return true;
}

bool FileJournal::read(int fd, std::uint64_t addr, std::size_t size, void* buf) const {
  if (!readAll(fd, buf, size, addr)) return false;
  char* dst = static_cast<char*>(buf);
  const std::uint64_t hi = std::min<std::uint64_t>(addr + size, orig_size_);
  for (auto it = pages_.lower_bound(addr / kPage); it != pages_.end() && it->first * kPage < hi; ++it) {
    const std::uint64_t start = it->first * kPage;
    const std::uint64_t lo = std::max(start, addr), top = std::min<std::uint64_t>(start + it->second.now.size(), hi);
    if (lo < top) std::memcpy(dst + (lo - addr), it->second.now.data() + (lo - start), top - lo);
  }
  return true;
}

bool FileJournal::settle(int fd, std::uint64_t new_size) {
  if (jfd_ < 0) return false;
  Timer timer(&stats_.seconds);
  // The bytes a truncation below the old size drops, as pages of their own.
  for (std::uint64_t start = new_size / kPage * kPage; start < orig_size_; start += kPage) {
    const std::uint64_t page = start / kPage;
    if (pages_.count(page)) continue;
    std::string old(std::min<std::uint64_t>(start + kPage, orig_size_) - start, '\0');
    if (!readAll(fd, old.data(), old.size(), start)) {
      setError("cannot read", path_, errno);
      return false;
    }
    pages_.emplace(page, Page{old, old});
  }
  if (pages_.empty()) return true;
  // 1. The old bytes into the journal, synced: from here on the file may be overwritten.
  for (auto& [page, pg] : pages_) {
    if (journalled_.count(page)) continue;  // its original bytes are in the journal already
    if (!appendRecord(page * kPage, pg.old)) return false;
    journalled_.insert(page);
  }
  ++stats_.syncs;
  if (::fsync(jfd_) != 0) {
    setError("cannot sync the journal", journalPath(), errno);
    return false;
  }
  // 2. The new bytes into the file (the sync comes at the driver's close).
  for (auto& [page, pg] : pages_) {
    if (pg.now == pg.old) continue;
    if (!writeAll(fd, pg.now.data(), pg.now.size(), page * kPage)) {
      setError("cannot write", path_, errno);
      return false;
    }
  }
  pages_.clear();
  return true;
}

void FileJournal::commit() {
  if (jfd_ < 0) return;
  if (failed_) throw std::runtime_error(path_ + ": not committed: a write of this modification failed");
  Timer timer(&stats_.seconds);
  stats_.syncs += 2;
  ::close(jfd_);
  jfd_ = -1;
  syncPath(path_);  // the driver synced at close; a file written by another path is synced too
  const std::string jp = journalPath();
  if (std::remove(jp.c_str()) != 0)
    throw std::runtime_error("cannot remove the journal " + jp + ": " + std::strerror(errno));
  syncPath(parentDir(path_));
}

void FileJournal::rollback() {
  if (jfd_ >= 0) {
    ::close(jfd_);
    jfd_ = -1;
  }
  recover();
}

}  // namespace fetalsim::scenarios
