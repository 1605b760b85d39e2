// The rollback journal under results.h5 (scenarios/results_journal.h): a modification that is
// not committed (a crash) is undone byte for byte, recovery is idempotent, and the driver
// refuses writes outside a journalled modification.
#include <doctest/doctest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "scenarios/results_journal.h"

using fetalsim::scenarios::FileJournal;
namespace fs = std::filesystem;

namespace {

std::string bytesOf(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TempDir {
  fs::path dir;
  TempDir() {
    char tmpl[] = "/tmp/fetalsim_journal_XXXXXX";
    dir = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(dir); }
};

// Append `n` values (v, v+1, ...) to the extendible dataset "x" (created if `create`).
void appendValues(hid_t file, bool create, std::size_t n, double v) {
  hid_t ds;
  hsize_t old = 0;
  if (create) {
    hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = 64;
    hid_t space = H5Screate_simple(1, &dims, &maxdims);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 1, &chunk);
    H5Pset_deflate(dcpl, 4);
    ds = H5Dcreate2(file, "x", H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Sclose(space);
  } else {
    ds = H5Dopen2(file, "x", H5P_DEFAULT);
    hid_t space = H5Dget_space(ds);
    H5Sget_simple_extent_dims(space, &old, nullptr);
    H5Sclose(space);
  }
  REQUIRE(ds >= 0);
  std::vector<double> data(n);
  for (std::size_t i = 0; i < n; ++i) data[i] = v + static_cast<double>(i);
  hsize_t total = old + n, start = old, count = n;
  REQUIRE(H5Dset_extent(ds, &total) >= 0);
  hid_t fspace = H5Dget_space(ds);
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &start, nullptr, &count, nullptr);
  hid_t mspace = H5Screate_simple(1, &count, nullptr);
  REQUIRE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, data.data()) >= 0);
  H5Sclose(mspace);
  H5Sclose(fspace);
  H5Dclose(ds);
}

// One modification through the journal; commit or leave it as a crash would.
void modify(FileJournal& j, bool create, std::size_t n, double v, bool commit) {
  j.begin();
  hid_t fapl = j.fileAccess();
  hid_t file = create ? H5Fcreate(j.path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl)
                      : H5Fopen(j.path().c_str(), H5F_ACC_RDWR, fapl);
  H5Pclose(fapl);
  REQUIRE(file >= 0);
  appendValues(file, create, n, v);
  REQUIRE(H5Fclose(file) >= 0);
  if (commit) j.commit();
}

std::vector<double> readValues(const fs::path& p) {
  hid_t file = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);
  hid_t ds = H5Dopen2(file, "x", H5P_DEFAULT);
  hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  std::vector<double> out(n);
  if (n) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(file);
  return out;
}

}  // namespace

TEST_CASE("results journal: an uncommitted modification is rolled back byte for byte, idempotently") {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  TempDir tmp;
  const fs::path file = tmp.dir / "results.h5";
  FileJournal j(file.string());
  modify(j, true, 100, 0.0, true);    // 100 values: a partly filled second chunk
  modify(j, false, 10, 100.0, true);  // in place: the last chunk, the chunk index, the header
  CHECK_FALSE(fs::exists(j.journalPath()));
  const std::string committed = bytesOf(file);
  REQUIRE(readValues(file).size() == 110);

  // A modification that was not committed (the process died after HDF5 wrote): the journal
  // is there, and the file differs.
  FileJournal crashed(file.string());
  modify(crashed, false, 500, 110.0, false);
  REQUIRE(fs::exists(crashed.journalPath()));
  CHECK(bytesOf(file) != committed);
  CHECK(readValues(file).size() == 610);
  const std::string journal = bytesOf(crashed.journalPath());
  CHECK(journal.size() > 24);  // it holds old bytes, not just its header

  FileJournal after(file.string());
  CHECK(after.recover());
  CHECK_FALSE(fs::exists(after.journalPath()));
  CHECK(bytesOf(file) == committed);
  const auto values = readValues(file);
  REQUIRE(values.size() == 110);
  CHECK(values[109] == 109.0);
  CHECK_FALSE(after.recover());  // nothing left to undo

  // A kill during recovery leaves the journal: recovering again gives the same file.
  { std::ofstream(after.journalPath(), std::ios::binary) << journal; }
  CHECK(after.recover());
  CHECK(bytesOf(file) == committed);

  // The modification, done again and committed, is kept.
  modify(after, false, 500, 110.0, true);
  CHECK(readValues(file).size() == 610);
}

TEST_CASE("results journal: a torn journal header means nothing was written, rollback of a created file") {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  TempDir tmp;
  const fs::path file = tmp.dir / "results.h5";
  FileJournal j(file.string());
  modify(j, true, 10, 0.0, true);
  const std::string committed = bytesOf(file);
  { std::ofstream(j.journalPath(), std::ios::binary) << "FSJRN"; }  // killed while writing it
  CHECK(j.recover());
  CHECK(bytesOf(file) == committed);
  CHECK_FALSE(fs::exists(j.journalPath()));

  // A file created within a modification that is rolled back returns to nothing.
  const fs::path other = tmp.dir / "other.h5";
  FileJournal k(other.string());
  modify(k, true, 10, 0.0, false);
  k.rollback();
  CHECK(fs::file_size(other) == 0);
}

TEST_CASE("results journal: the driver refuses to open a file for writing outside a modification") {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  TempDir tmp;
  const fs::path file = tmp.dir / "results.h5";
  FileJournal j(file.string());
  modify(j, true, 10, 0.0, true);
  hid_t fapl = j.fileAccess();
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, fapl);
  H5Pclose(fapl);
  CHECK(f < 0);
  if (f >= 0) H5Fclose(f);
  CHECK(fetalsim::scenarios::takeDriverError().find("without a journal") != std::string::npos);
}
