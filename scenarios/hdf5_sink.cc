#include "scenarios/hdf5_sink.h"

#include <hdf5.h>

#include <stdexcept>
#include <type_traits>

#include "scenarios/results_journal.h"

namespace fetalsim::scenarios {

namespace {

// RAII for HDF5 identifiers.
struct Hid {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Hid(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Hid() {
    if (id >= 0 && close) close(id);
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  operator hid_t() const { return id; }
};

[[noreturn]] void fail(const std::string& what, const std::string& path) {
  const std::string cause = takeDriverError();
  throw std::runtime_error(path + ": HDF5 " + what + " failed" + (cause.empty() ? "" : " (" + cause + ")"));
}
void ok(herr_t rc, const std::string& what, const std::string& path) {
  if (rc < 0) fail(what, path);
}
hid_t okid(hid_t id, const std::string& what, const std::string& path) {
  if (id < 0) fail(what, path);
  return id;
}

void writeStringsAttr(hid_t obj, const char* name, const std::vector<std::string>& values,
                      const std::string& path) {
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  Hid type(okid(H5Tcopy(H5T_C_S1), "H5Tcopy", path), H5Tclose);
  ok(H5Tset_size(type, H5T_VARIABLE), "H5Tset_size", path);
  hsize_t n = values.size();
  Hid space(okid(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", path), H5Sclose);
  Hid attr(okid(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2", path), H5Aclose);
  ok(H5Awrite(attr, type, ptrs.data()), "H5Awrite", path);
}

void writeDoubleAttr(hid_t obj, const char* name, double v, const std::string& path) {
  Hid space(okid(H5Screate(H5S_SCALAR), "H5Screate", path), H5Sclose);
  Hid attr(okid(H5Acreate2(obj, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2", path), H5Aclose);
  ok(H5Awrite(attr, H5T_NATIVE_DOUBLE, &v), "H5Awrite", path);
}

// An extendible chunked dataset of rank 1 (width 0) or 2.
void createDataset(hid_t parent, const char* name, std::size_t width, const std::string& path) {
  const int rank = width == 0 ? 1 : 2;
  hsize_t dims[2] = {0, width}, maxdims[2] = {H5S_UNLIMITED, width};
  const hsize_t rows_per_chunk = width == 0 ? 4096 : std::max<hsize_t>(64, 32768 / width);
  hsize_t chunk[2] = {rows_per_chunk, width};
  Hid space(okid(H5Screate_simple(rank, dims, maxdims), "H5Screate_simple", path), H5Sclose);
  Hid dcpl(okid(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", path), H5Pclose);
  ok(H5Pset_chunk(dcpl, rank, chunk), "H5Pset_chunk", path);
  ok(H5Pset_shuffle(dcpl), "H5Pset_shuffle", path);
  ok(H5Pset_deflate(dcpl, 4), "H5Pset_deflate", path);
  ok(H5Pset_obj_track_times(dcpl, 0), "H5Pset_obj_track_times", path);
  Hid ds(okid(H5Dcreate2(parent, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
              "H5Dcreate2", path), H5Dclose);
}

// An extendible dataset of snapshots (N, rows, cols), one snapshot per chunk.
void createMatrixDataset(hid_t parent, const dynamics::MatrixShape& m, const std::string& path) {
  hsize_t dims[3] = {0, m.rows, m.cols}, maxdims[3] = {H5S_UNLIMITED, m.rows, m.cols};
  hsize_t chunk[3] = {1, m.rows, m.cols};
  Hid space(okid(H5Screate_simple(3, dims, maxdims), "H5Screate_simple", path), H5Sclose);
  Hid dcpl(okid(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", path), H5Pclose);
  ok(H5Pset_chunk(dcpl, 3, chunk), "H5Pset_chunk", path);
  ok(H5Pset_shuffle(dcpl), "H5Pset_shuffle", path);
  ok(H5Pset_deflate(dcpl, 4), "H5Pset_deflate", path);
  ok(H5Pset_obj_track_times(dcpl, 0), "H5Pset_obj_track_times", path);
  Hid ds(okid(H5Dcreate2(parent, m.name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
              "H5Dcreate2", path), H5Dclose);
  // Axis labels only when short: a label per tactile point would be a large attribute.
  constexpr std::size_t kMaxLabels = 256;
  if (!m.row_labels.empty() && m.row_labels.size() <= kMaxLabels)
    writeStringsAttr(ds, "row_labels", m.row_labels, path);
  if (!m.col_labels.empty() && m.col_labels.size() <= kMaxLabels)
    writeStringsAttr(ds, "col_labels", m.col_labels, path);
}

// Append `snapshots` snapshots of matrix m at index `at`. `data` holds the buffered rows of the
// group, `width` values each; m's values are those at [offset, offset + rows·cols) of each row.
void appendMatrix(hid_t parent, const dynamics::MatrixShape& m, std::uint64_t at, const double* data,
                  std::size_t snapshots, std::size_t width, std::size_t offset, const std::string& path) {
  if (snapshots == 0) return;
  Hid ds(okid(H5Dopen2(parent, m.name.c_str(), H5P_DEFAULT), "H5Dopen2", path), H5Dclose);
  hsize_t newdims[3] = {at + snapshots, m.rows, m.cols};
  ok(H5Dset_extent(ds, newdims), "H5Dset_extent", path);
  Hid fspace(okid(H5Dget_space(ds), "H5Dget_space", path), H5Sclose);
  hsize_t fstart[3] = {at, 0, 0}, fcount[3] = {snapshots, m.rows, m.cols};
  ok(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, fstart, nullptr, fcount, nullptr), "H5Sselect_hyperslab",
     path);
  // The buffer as (snapshots, width): select this matrix's columns of every buffered row.
  hsize_t mdims[2] = {snapshots, width}, mstart[2] = {0, offset}, mcount[2] = {snapshots, m.rows * m.cols};
  Hid mspace(okid(H5Screate_simple(2, mdims, nullptr), "H5Screate_simple", path), H5Sclose);
  ok(H5Sselect_hyperslab(mspace, H5S_SELECT_SET, mstart, nullptr, mcount, nullptr), "H5Sselect_hyperslab",
     path);
  ok(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, data), "H5Dwrite", path);
}

void cutMatrix(hid_t parent, const dynamics::MatrixShape& m, std::uint64_t snapshots,
               const std::string& path) {
  Hid ds(okid(H5Dopen2(parent, m.name.c_str(), H5P_DEFAULT), "H5Dopen2", path), H5Dclose);
  hsize_t dims[3] = {snapshots, m.rows, m.cols};
  ok(H5Dset_extent(ds, dims), "H5Dset_extent", path);
}

// Append `rows` rows (rank 1 when width == 0) at row `at`.
void appendRows(hid_t parent, const char* name, std::size_t width, std::uint64_t at,
                const double* data, std::size_t rows, const std::string& path) {
  if (rows == 0) return;
  Hid ds(okid(H5Dopen2(parent, name, H5P_DEFAULT), "H5Dopen2", path), H5Dclose);
  const int rank = width == 0 ? 1 : 2;
  hsize_t newdims[2] = {at + rows, width};
  ok(H5Dset_extent(ds, newdims), "H5Dset_extent", path);
  Hid fspace(okid(H5Dget_space(ds), "H5Dget_space", path), H5Sclose);
  hsize_t start[2] = {at, 0}, count[2] = {rows, width};
  ok(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr), "H5Sselect_hyperslab", path);
  Hid mspace(okid(H5Screate_simple(rank, count, nullptr), "H5Screate_simple", path), H5Sclose);
  ok(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, data), "H5Dwrite", path);
}

void cutRows(hid_t parent, const char* name, std::size_t width, std::uint64_t rows, const std::string& path) {
  Hid ds(okid(H5Dopen2(parent, name, H5P_DEFAULT), "H5Dopen2", path), H5Dclose);
  hsize_t dims[2] = {rows, width};
  ok(H5Dset_extent(ds, dims), "H5Dset_extent", path);
}

std::uint64_t datasetRows(hid_t parent, const char* name, const std::string& path) {
  Hid ds(okid(H5Dopen2(parent, name, H5P_DEFAULT), "H5Dopen2", path), H5Dclose);
  Hid space(okid(H5Dget_space(ds), "H5Dget_space", path), H5Sclose);
  hsize_t dims[2] = {0, 0};
  if (H5Sget_simple_extent_dims(space, dims, nullptr) < 0) fail("H5Sget_simple_extent_dims", path);
  return dims[0];
}

}  // namespace

const std::vector<std::string>& solverStatColumns() {
  static const std::vector<std::string> c = {"t", "steps", "rhs_evals", "error_test_fails",
                                             "nonlin_iters", "nonlin_conv_fails", "lin_iters",
                                             "lin_conv_fails", "jac_evals", "reinits"};
  return c;
}

Hdf5Sink::Hdf5Sink(const std::string& path, const std::vector<dynamics::OutputGroupSpec>& groups,
                   const std::vector<dynamics::GroupSampling>& sampling, bool create)
    : path_(path), journal_(std::make_unique<FileJournal>(path)) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions, not stderr dumps
  for (std::size_t g = 0; g < groups.size(); ++g) {
    Group gr;
    gr.name = groups[g].name;
    gr.width = groups[g].width();
    gr.matrices = groups[g].matrices;
    gr.enabled = sampling[g].rate > 0;
    groups_.push_back(gr);
  }
  if (create) {
    modify(true, [&](hid_t file) {
      Hid gcpl(okid(H5Pcreate(H5P_GROUP_CREATE), "H5Pcreate", path_), H5Pclose);
      ok(H5Pset_obj_track_times(gcpl, 0), "H5Pset_obj_track_times", path_);
      for (std::size_t g = 0; g < groups.size(); ++g) {
        if (!groups_[g].enabled) continue;
        Hid grp(okid(H5Gcreate2(file, groups[g].name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), "H5Gcreate2", path_),
                H5Gclose);
        createDataset(grp, "time", 0, path_);
        if (groups[g].isMatrixGroup()) {
          std::vector<std::string> names;
          for (const auto& m : groups[g].matrices) {
            createMatrixDataset(grp, m, path_);
            names.push_back(m.name);
          }
          writeStringsAttr(grp, "matrices", names, path_);
        } else {
          createDataset(grp, "data", groups_[g].width, path_);
          writeStringsAttr(grp, "columns", groups[g].columns, path_);
        }
        writeDoubleAttr(grp, "rate_hz", sampling[g].rate, path_);
        writeDoubleAttr(grp, "window_s", sampling[g].window, path_);
      }
      Hid solver(okid(H5Gcreate2(file, "solver", H5P_DEFAULT, gcpl, H5P_DEFAULT), "H5Gcreate2", path_), H5Gclose);
      createDataset(solver, "stats", solverStatColumns().size(), path_);
      writeStringsAttr(solver, "columns", solverStatColumns(), path_);
    });
  } else {
    // A modification that a kill interrupted is undone first: the file is then exactly as
    // at its last complete flush.
    journal_->recover();
    Hid file(okid(H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open " + path_, path_), H5Fclose);
    for (auto& gr : groups_) {
      if (!gr.enabled) continue;
      Hid grp(okid(H5Gopen2(file, gr.name.c_str(), H5P_DEFAULT), "open group " + gr.name, path_), H5Gclose);
      gr.rows_on_disk = datasetRows(grp, "time", path_);
    }
    Hid solver(okid(H5Gopen2(file, "solver", H5P_DEFAULT), "open group solver", path_), H5Gclose);
    stats_rows_ = datasetRows(solver, "stats", path_);
  }
}

Hdf5Sink::~Hdf5Sink() = default;

static_assert(std::is_same_v<hid_t, std::int64_t>, "Hdf5Sink::modify passes an hid_t as std::int64_t");

void Hdf5Sink::modify(bool create, const std::function<void(std::int64_t)>& body) {
  if (failed_)
    throw std::runtime_error(path_ + ": not written: an earlier write to it failed (it holds what its last "
                             "complete flush wrote)");
  journal_->begin();
  hid_t file = -1;
  try {
    Hid fapl(journal_->fileAccess(), H5Pclose);
    if (create) {
      Hid fcpl(okid(H5Pcreate(H5P_FILE_CREATE), "H5Pcreate", path_), H5Pclose);
      file = okid(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, fcpl, fapl), "create " + path_, path_);
    } else {
      file = okid(H5Fopen(path_.c_str(), H5F_ACC_RDWR, fapl), "open " + path_, path_);
    }
    body(file);
    const herr_t closed = H5Fclose(file);
    file = -1;
    if (journal_->failed()) fail("write", path_);  // the driver's failures are not HDF5's
    ok(closed, "H5Fclose", path_);
    journal_->commit();
  } catch (...) {
    // Undo the partial modification: the file returns to its last complete flush, and nothing
    // more is written to it by this process. The driver discards HDF5's writes from here on,
    // so that this close releases the file.
    failed_ = true;
    journal_->setFailed();
    if (file >= 0) H5Fclose(file);
    try {
      journal_->rollback();
    } catch (const std::exception& e) {
      throw std::runtime_error(path_ + ": a write failed and the file could not be restored: " + e.what() +
                               " (the journal " + journal_->journalPath() +
                               " is kept; `fetalsim resume` restores the file from it)");
    }
    throw;
  }
}

void Hdf5Sink::writeStatic(const std::string& name, const std::vector<std::string>& columns,
                           const std::vector<double>& data, const std::vector<std::string>& labels) {
  modify(false, [&](hid_t file) {
    Hid gcpl(okid(H5Pcreate(H5P_GROUP_CREATE), "H5Pcreate", path_), H5Pclose);
    ok(H5Pset_obj_track_times(gcpl, 0), "H5Pset_obj_track_times", path_);
    const htri_t exists = H5Lexists(file, "model", H5P_DEFAULT);
    if (exists < 0) fail("H5Lexists", path_);
    if (exists == 0) {
      Hid g(okid(H5Gcreate2(file, "model", H5P_DEFAULT, gcpl, H5P_DEFAULT), "H5Gcreate2", path_), H5Gclose);
    }
    Hid model(okid(H5Gopen2(file, "model", H5P_DEFAULT), "open group model", path_), H5Gclose);
    const hsize_t dims[2] = {columns.empty() ? 0 : data.size() / columns.size(), columns.size()};
    Hid space(okid(H5Screate_simple(2, dims, nullptr), "H5Screate_simple", path_), H5Sclose);
    Hid dcpl(okid(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", path_), H5Pclose);
    ok(H5Pset_obj_track_times(dcpl, 0), "H5Pset_obj_track_times", path_);
    Hid ds(okid(H5Dcreate2(model, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), "H5Dcreate2",
                path_),
           H5Dclose);
    ok(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "H5Dwrite", path_);
    writeStringsAttr(ds, "columns", columns, path_);
    if (!labels.empty()) writeStringsAttr(ds, "labels", labels, path_);
  });
}

void Hdf5Sink::append(std::size_t group, double t, const double* row) {
  Group& g = groups_[group];
  if (!g.enabled) return;
  g.times.push_back(t);
  g.data.insert(g.data.end(), row, row + g.width);
}

void Hdf5Sink::flush(double t, const dynamics::SolverStats& s) {
  // The counters change only after the whole modification is durable.
  std::vector<std::uint64_t> rows_after;
  modify(false, [&](hid_t file) {
    for (auto& g : groups_) {
      rows_after.push_back(g.rows_on_disk + g.times.size());
      if (!g.enabled || g.times.empty()) continue;
      Hid grp(okid(H5Gopen2(file, g.name.c_str(), H5P_DEFAULT), "open group " + g.name, path_), H5Gclose);
      appendRows(grp, "time", 0, g.rows_on_disk, g.times.data(), g.times.size(), path_);
      if (g.matrices.empty()) {
        appendRows(grp, "data", g.width, g.rows_on_disk, g.data.data(), g.times.size(), path_);
      } else {
        std::size_t offset = 0;
        for (const auto& m : g.matrices) {
          appendMatrix(grp, m, g.rows_on_disk, g.data.data(), g.times.size(), g.width, offset, path_);
          offset += m.rows * m.cols;
        }
      }
    }
    const double row[] = {t,
                          static_cast<double>(s.steps),
                          static_cast<double>(s.rhs_evals),
                          static_cast<double>(s.error_test_fails),
                          static_cast<double>(s.nonlin_iters),
                          static_cast<double>(s.nonlin_conv_fails),
                          static_cast<double>(s.lin_iters),
                          static_cast<double>(s.lin_conv_fails),
                          static_cast<double>(s.jac_evals),
                          static_cast<double>(s.reinits)};
    Hid solver(okid(H5Gopen2(file, "solver", H5P_DEFAULT), "open group solver", path_), H5Gclose);
    appendRows(solver, "stats", solverStatColumns().size(), stats_rows_, row, 1, path_);
  });
  for (std::size_t i = 0; i < groups_.size(); ++i) {
    groups_[i].rows_on_disk = rows_after[i];
    groups_[i].times.clear();
    groups_[i].data.clear();
  }
  ++stats_rows_;
}

std::vector<std::uint64_t> Hdf5Sink::rows() const {
  std::vector<std::uint64_t> r;
  for (const auto& g : groups_) r.push_back(g.rows_on_disk);
  r.push_back(stats_rows_);
  return r;
}

void Hdf5Sink::truncate(const std::vector<std::uint64_t>& rows) {
  if (rows.size() != groups_.size() + 1)
    throw std::runtime_error(path_ + ": checkpoint lists another set of groups than the file");
  for (std::size_t i = 0; i < groups_.size(); ++i)
    if (groups_[i].enabled && rows[i] > groups_[i].rows_on_disk)
      throw std::runtime_error(path_ + ": group '" + groups_[i].name + "' has " +
                               std::to_string(groups_[i].rows_on_disk) + " rows, fewer than the checkpoint's " +
                               std::to_string(rows[i]));
  if (rows.back() > stats_rows_)
    throw std::runtime_error(path_ + ": /solver/stats has fewer rows than the checkpoint expects");
  modify(false, [&](hid_t file) {
    for (std::size_t i = 0; i < groups_.size(); ++i) {
      const Group& g = groups_[i];
      if (!g.enabled) continue;
      Hid grp(okid(H5Gopen2(file, g.name.c_str(), H5P_DEFAULT), "open group " + g.name, path_), H5Gclose);
      cutRows(grp, "time", 0, rows[i], path_);
      if (g.matrices.empty())
        cutRows(grp, "data", g.width, rows[i], path_);
      else
        for (const auto& m : g.matrices) cutMatrix(grp, m, rows[i], path_);
    }
    Hid solver(okid(H5Gopen2(file, "solver", H5P_DEFAULT), "open group solver", path_), H5Gclose);
    cutRows(solver, "stats", solverStatColumns().size(), rows.back(), path_);
  });
  for (std::size_t i = 0; i < groups_.size(); ++i) {
    groups_[i].times.clear();
    groups_[i].data.clear();
    if (groups_[i].enabled) groups_[i].rows_on_disk = rows[i];
  }
  stats_rows_ = rows.back();
}

}  // namespace fetalsim::scenarios
