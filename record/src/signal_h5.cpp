// The HDF5 signal file (docs/outputs.md, "signals.h5"): the dataset `signals`, float64,
// rows x columns, extendible in rows and chunked by column (a chunk holds 2048 rows of one
// column, so that reading a column reads that column only), with the attributes `columns`
// (the names, in order), `index_columns` and, per index column C, `index.C` (its name
// table); the root's attributes `dexphase_format` ("signals") and
// `dexphase_format_version` (1). Written in SWMR mode (HDF5 1.10): each flush extends the
// dataset by whole rows, writes them and flushes the dataset, so that a reader, or a
// killed run's file, sees whole flushes only. The chunks go to the file as raw bytes
// (H5Dwrite_chunk: float64 little-endian, which is this machine's double).
#include <hdf5.h>

#include <algorithm>
#include <bit>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "signal_sink.hpp"

namespace dexphase::record::detail {
namespace {

// a chunk: this many rows of one column (16 KiB); the rows wait in tiles of kTileRows
constexpr hsize_t kChunkRows = 2048;
constexpr hsize_t kTileRows = 64;
static_assert(kChunkRows % kTileRows == 0);
// the chunks are written as the memory holds them, into an IEEE float64 little-endian dataset
static_assert(std::endian::native == std::endian::little && std::numeric_limits<double>::is_iec559);

// HDF5 keeps an error stack per thread and prints it by default: dexphase reports its own
void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// the innermost message of the thread's error stack, e.g. "unable to open file"
std::string h5_error(const std::string& what) {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
        if (n == 0 && e->desc) *static_cast<std::string*>(data) = e->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail.empty() ? what : what + ": " + detail;
}

// an identifier closed with its own close function
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  herr_t reset() {
    herr_t r = 0;
    if (id_ >= 0 && close_) r = close_(id_);
    id_ = H5I_INVALID_HID;
    return r;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

Handle vlen_string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

// an attribute of `strings` (a 1-D array of variable-length UTF-8 strings) on `obj`
bool write_string_list(hid_t obj, const char* name, const std::vector<std::string>& strings) {
  const hsize_t n = strings.size();
  Handle space(n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL), H5Sclose);
  Handle type = vlen_string_type();
  Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok()) return false;
  if (n == 0) return true;
  std::vector<const char*> p;
  for (const std::string& s : strings) p.push_back(s.c_str());
  return H5Awrite(attr.get(), type.get(), p.data()) >= 0;
}

bool write_scalar_attr(hid_t obj, const char* name, const std::string& value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle type = vlen_string_type();
  Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* p = value.c_str();
  return attr.ok() && H5Awrite(attr.get(), type.get(), &p) >= 0;
}

bool write_scalar_attr(hid_t obj, const char* name, int value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name, H5T_STD_I32LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return attr.ok() && H5Awrite(attr.get(), H5T_NATIVE_INT, &value) >= 0;
}

class H5Sink final : public SignalSink {
 public:
  H5Sink(const std::string& path, const SinkColumns& columns) : path_(path), columns_(columns.names->size()) {
    quiet();
    const std::vector<std::string>& names = *columns.names;
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // SWMR needs the 1.10 file format
    H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    file_ = Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
    if (!file_.ok()) throw std::runtime_error(path + ": " + h5_error("cannot create the HDF5 file"));
    if (!write_scalar_attr(file_.get(), "dexphase_format", std::string("signals")) ||
        !write_scalar_attr(file_.get(), "dexphase_format_version", 1))
      fail(h5_error("cannot write the file's attributes"));
    // rows x columns, stored by column: a chunk is kChunkRows rows of one column
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    const hsize_t chunk[2] = {kChunkRows, 1};
    H5Pset_chunk(dcpl.get(), 2, chunk);
    const hsize_t dims[2] = {0, columns_}, max_dims[2] = {H5S_UNLIMITED, columns_};
    Handle space(H5Screate_simple(2, dims, max_dims), H5Sclose);
    dataset_ = Handle(H5Dcreate2(file_.get(), "signals", H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                      H5Dclose);
    if (!dataset_.ok()) fail(h5_error("cannot create the dataset `signals`"));
    std::vector<std::string> index_columns;
    for (std::size_t c = 0; c < names.size(); ++c)
      if ((*columns.index)[c]) index_columns.push_back(names[c]);
    if (!write_string_list(dataset_.get(), "columns", names) ||
        !write_string_list(dataset_.get(), "index_columns", index_columns))
      fail(h5_error("cannot write the column names"));
    for (std::size_t c = 0; c < names.size(); ++c)
      if ((*columns.index)[c] && !write_string_list(dataset_.get(), ("index." + names[c]).c_str(), (*columns.tables)[c]))
        fail(h5_error("column `" + names[c] + "`: cannot write its name table"));
    if (H5Fstart_swmr_write(file_.get()) < 0) fail(h5_error("cannot start SWMR writing"));
    chunk_ = PageBuffer<double>(columns_ * kChunkRows);
    rows_.reserve(columns_ * kTileRows);
  }

  // A row waits as it came (row after row); a chunk's worth of rows, or a flush, moves
  // them into the columns' chunks in tiles (a row scattered over the columns at once
  // would touch a page per column: 4 times the module's cost) and a full chunk goes to
  // the file whole (direct chunk write: no selection, no conversion, one copy).
  void add_row(const double* r) override {
    rows_.insert(rows_.end(), r, r + columns_);
    dirty_ = true;
    if (rows_.size() == kTileRows * columns_) transpose();
    if (fill_ + rows_.size() / columns_ == kChunkRows) {
      transpose();
      write_chunks();
      ++chunk_index_;
      fill_ = 0;  // the chunks' old values stay beyond the extent, never read
    }
  }

  // full chunks are in the file already: a flush is due by time only
  std::size_t pending_bytes() const override { return 0; }

  // The partial chunks, then the dataset's extent to every row so far, then the dataset's
  // metadata to the file.
  bool flush(std::string& error) override {
    if (dirty_) {
      transpose();
      write_chunks();
    }
    if (!failed_.empty()) error = failed_;
    return failed_.empty();
  }

  bool close(std::string& error) override {
    quiet();
    dataset_.reset();
    if (file_.reset() < 0) {
      error = h5_error("cannot close the HDF5 file");
      return false;
    }
    return true;
  }

 private:
  [[noreturn]] void fail(const std::string& what) {
    dataset_.reset();
    file_.reset();
    throw std::runtime_error(path_ + ": " + what);
  }

  std::string path_;
  hsize_t columns_;
  Handle file_;
  Handle dataset_;
  // Extend the dataset to the rows so far, write the current chunk of every column (as
  // far as it is filled; the rest, beyond the extent, is zeros or an earlier chunk's rows)
  // and flush the metadata.
  // Once something failed, nothing more is written.
  void write_chunks() {
    dirty_ = false;
    if (!failed_.empty()) return;
    quiet();
    const hid_t ds = dataset_.get();
    const hsize_t rows = chunk_index_ * kChunkRows + fill_, total[2] = {rows, columns_};
    // the extent first (a chunk is written only within it); readers see it with the
    // dataset's metadata, at the flush after the chunks
    bool ok = H5Dset_extent(ds, total) >= 0;
    for (hsize_t c = 0; c < columns_ && ok; ++c) {
      const hsize_t offset[2] = {chunk_index_ * kChunkRows, c};
      ok = H5Dwrite_chunk(ds, H5P_DEFAULT, 0, offset, kChunkRows * sizeof(double), &chunk_[c * kChunkRows]) >= 0;
    }
    ok = ok && H5Dflush(ds) >= 0;
    if (!ok) failed_ = h5_error("cannot append rows");
  }

  // The waiting rows (at most a tile) into the columns' chunks after the `fill_` rows
  // they hold.
  // A block of 8 columns at a time: each cache line of a row is read once (a column at a
  // time would read the tile's 64 rows, 50 KB of 98 columns, once per column, from L2).
  void transpose() {
    const hsize_t n = rows_.size() / columns_;
    for (hsize_t c0 = 0; c0 < columns_; c0 += kBlockColumns) {
      const hsize_t width = std::min<hsize_t>(kBlockColumns, columns_ - c0);
      double* out = &chunk_[c0 * kChunkRows + fill_];
      const double* in = rows_.data() + c0;
      if (width == kBlockColumns) {
        for (hsize_t r = 0; r < n; ++r, in += columns_)
          for (hsize_t k = 0; k < kBlockColumns; ++k) out[k * kChunkRows + r] = in[k];
      } else {
        for (hsize_t r = 0; r < n; ++r, in += columns_)
          for (hsize_t k = 0; k < width; ++k) out[k * kChunkRows + r] = in[k];
      }
    }
    fill_ += n;
    rows_.clear();
  }
  static constexpr hsize_t kBlockColumns = 8;

  std::vector<double> rows_;   // rows not yet in the chunks (less than a tile), row after row
  PageBuffer<double> chunk_;   // columns x kChunkRows: each column's current chunk (zeros at first)
  hsize_t chunk_index_ = 0;    // its index (rows chunk_index_ * kChunkRows on)
  hsize_t fill_ = 0;           // rows in it (the waiting rows not counted)
  bool dirty_ = false;         // rows added since the last write
  std::string failed_;
};

}  // namespace

}  // namespace dexphase::record::detail

namespace dexphase::record::detail {
namespace {

std::vector<std::string> read_string_list(hid_t obj, const char* name) {
  std::vector<std::string> out;
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!attr.ok()) return out;
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  Handle type = vlen_string_type();
  std::vector<char*> p(n > 0 ? static_cast<std::size_t>(n) : 0);
  if (n > 0 && H5Aread(attr.get(), type.get(), p.data()) >= 0) {
    for (char* s : p) out.emplace_back(s ? s : "");
    H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, p.data());
  }
  return out;
}

void read_table(const std::string& path, std::vector<std::string>& names, std::vector<std::vector<double>>& columns) {
  quiet();
  // SWMR read: a file that is being written, or that a killed run left
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) file = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw std::runtime_error(path + ": " + h5_error("not an HDF5 file dexphase can open"));
  Handle ds(H5Dopen2(file.get(), "signals", H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) throw std::runtime_error(path + ": no dataset `signals` (not a dexphase signal file)");
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  hsize_t dims[2] = {0, 0};
  if (H5Sget_simple_extent_ndims(space.get()) != 2 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0)
    throw std::runtime_error(path + ": dataset `signals` is not rows x columns");
  names = read_string_list(ds.get(), "columns");
  if (names.size() != dims[1])
    throw std::runtime_error(path + ": dataset `signals` has " + std::to_string(dims[1]) + " columns and its `columns` " +
                             "attribute " + std::to_string(names.size()) + " names");
  std::vector<double> values(dims[0] * dims[1]);
  if (!values.empty() && H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    throw std::runtime_error(path + ": " + h5_error("cannot read dataset `signals`"));
  columns.assign(dims[1], std::vector<double>(dims[0]));
  for (hsize_t r = 0; r < dims[0]; ++r)
    for (hsize_t c = 0; c < dims[1]; ++c) columns[c][r] = values[r * dims[1] + c];
}

}  // namespace
}  // namespace dexphase::record::detail

extern "C" __attribute__((visibility("default"))) void dexphase_record_read_h5_v1(
    const std::string& path, std::vector<std::string>& names, std::vector<std::vector<double>>& columns) {
  dexphase::record::detail::read_table(path, names, columns);
}

// the module's entry point (signal_sink.hpp, DEXPHASE_RECORD_H5_ENTRY)
extern "C" __attribute__((visibility("default"))) dexphase::record::detail::SignalSink*
dexphase_record_make_h5_sink_v1(const std::string& path, const dexphase::record::detail::SinkColumns& columns) {
  return new dexphase::record::detail::H5Sink(path, columns);
}
