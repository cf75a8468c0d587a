// SignalLog in HDF5 (signals.h5, docs/outputs.md) read back with the HDF5 C library
// itself, and the log's ring options: waiting instead of dropping, rings sized for a run.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "dexphase/record/run_reader.hpp"
#include "dexphase/record/signal_log.hpp"

namespace dexphase::record {
namespace {

namespace fs = std::filesystem;

std::string work_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dexphase_signal_h5_test_" + std::to_string(::getpid())) / name;
  fs::create_directories(d);
  return d.string();
}

std::vector<std::string> string_list(hid_t obj, const char* name) {
  std::vector<std::string> out;
  const hid_t attr = H5Aopen(obj, name, H5P_DEFAULT);
  if (attr < 0) return out;
  const hid_t space = H5Aget_space(attr);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  std::vector<char*> p(static_cast<std::size_t>(n));
  if (n > 0 && H5Aread(attr, type, p.data()) >= 0) {
    for (char* s : p) out.emplace_back(s);
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, p.data());
  }
  H5Tclose(type);
  H5Sclose(space);
  H5Aclose(attr);
  return out;
}

struct H5Table {
  std::vector<std::string> columns, index_columns;
  std::vector<std::vector<std::string>> index_tables;  // per index column
  hsize_t rows = 0, cols = 0, chunk_rows = 0, chunk_cols = 0;
  std::vector<double> values;  // rows x cols
  double at(hsize_t r, hsize_t c) const { return values[r * cols + c]; }
};

H5Table read_table(const std::string& path) {
  H5Table t;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT);
  EXPECT_GE(file, 0) << path;
  if (file < 0) return t;
  const hid_t ds = H5Dopen2(file, "signals", H5P_DEFAULT);
  EXPECT_GE(ds, 0);
  t.columns = string_list(ds, "columns");
  t.index_columns = string_list(ds, "index_columns");
  for (const std::string& c : t.index_columns) t.index_tables.push_back(string_list(ds, ("index." + c).c_str()));
  const hid_t space = H5Dget_space(ds);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  t.rows = dims[0];
  t.cols = dims[1];
  const hid_t dcpl = H5Dget_create_plist(ds);
  hsize_t chunk[2] = {0, 0};
  H5Pget_chunk(dcpl, 2, chunk);
  t.chunk_rows = chunk[0];
  t.chunk_cols = chunk[1];
  t.values.resize(t.rows * t.cols);
  if (!t.values.empty()) {
    EXPECT_GE(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.values.data()), 0);
  }
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(file);
  return t;
}

std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

TEST(SignalLogH5, HoldsEveryRowAndEveryBitAcrossChunks) {
  SignalLogOptions o;
  o.format = SignalFormat::kHdf5;
  o.capacity_rows = 512;  // the writer drains many times over
  o.wait_when_full = true;
  SignalLog log(o);
  const int t = log.add_column("t");
  const int phase = log.add_index_column("phase", {"Top", "Reach", "Grasp"});
  const int x = log.add_column("q.finger/joint");  // a `/` is part of the name, not a group
  const std::string path = work_dir("rows") + "/signals.h5";
  log.open(path);
  constexpr int kRows = 10000;  // four full chunks of 2048 and a partial one
  for (int i = 0; i < kRows; ++i) {
    log.set(t, i * 1e-3);
    log.set(phase, i < 10 ? -1 : i % 3);
    log.set(x, i == 7 ? std::numeric_limits<double>::quiet_NaN()
               : i == 8 ? -std::numeric_limits<double>::infinity()
                        : std::sin(0.001 * i) / 3.0);
    ASSERT_TRUE(log.commit()) << "row " << i;
  }
  log.close();
  EXPECT_EQ(log.written(), static_cast<std::uint64_t>(kRows));
  EXPECT_EQ(log.dropped(), 0u);

  const H5Table table = read_table(path);
  EXPECT_EQ(table.columns, (std::vector<std::string>{"t", "phase", "q.finger/joint"}));
  EXPECT_EQ(table.index_columns, std::vector<std::string>{"phase"});
  ASSERT_EQ(table.index_tables.size(), 1u);
  EXPECT_EQ(table.index_tables[0], (std::vector<std::string>{"Top", "Reach", "Grasp"}));
  EXPECT_EQ(table.chunk_rows, 2048u) << "stored by column";
  EXPECT_EQ(table.chunk_cols, 1u) << "stored by column";
  ASSERT_EQ(table.rows, static_cast<hsize_t>(kRows));
  ASSERT_EQ(table.cols, 3u);
  for (int i = 0; i < kRows; ++i) {
    const auto r = static_cast<hsize_t>(i);
    ASSERT_EQ(bits(table.at(r, 0)), bits(i * 1e-3)) << "row " << i;
    ASSERT_EQ(table.at(r, 1), i < 10 ? -1.0 : i % 3) << "row " << i;
    if (i == 7) {
      EXPECT_TRUE(std::isnan(table.at(r, 2)));
    } else if (i == 8) {
      EXPECT_EQ(table.at(r, 2), -std::numeric_limits<double>::infinity());
    } else {
      ASSERT_EQ(bits(table.at(r, 2)), bits(std::sin(0.001 * i) / 3.0)) << "row " << i << ": every bit";
    }
  }
}

TEST(SignalLogH5, TheRunReaderReadsItAsItReadsCsv) {
  const std::string dir = work_dir("reader");
  for (const SignalFormat f : {SignalFormat::kCsv, SignalFormat::kHdf5}) {
    SignalLogOptions o;
    o.format = f;
    SignalLog log(o);
    const int t = log.add_column("t");
    const int p = log.add_index_column("phase", {"A", "B"});
    const int x = log.add_column("x");
    log.open(dir + "/signals." + signal_format_name(f));
    for (int i = 0; i < 5000; ++i) {
      log.set(t, i / 1000.0);  // the double nearest i/1000, as the CSV's text reads back
      log.set(p, i % 2);
      log.set(x, i * 0.25);
      ASSERT_TRUE(log.commit());
    }
    log.close();
  }
  const Signals csv = Signals::parse(
      [&] {
        std::FILE* fp = std::fopen((dir + "/signals.csv").c_str(), "r");
        std::string text;
        char buf[65536];
        for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, fp)) > 0;) text.append(buf, n);
        std::fclose(fp);
        return text;
      }(),
      dir + "/signals.csv");
  const Signals h5 = Signals::read_h5(dir + "/signals.h5");
  EXPECT_EQ(h5.names(), csv.names());
  ASSERT_EQ(h5.rows(), 5000u);
  for (const char* c : {"t", "phase", "x"}) EXPECT_EQ(h5.at(c), csv.at(c)) << c;
  EXPECT_THROW(Signals::read_h5(dir + "/signals.csv"), RunReadError) << "a CSV is not HDF5";
  try {
    Signals::read_h5(dir + "/absent.h5");
    FAIL() << "no throw";
  } catch (const RunReadError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir + "/absent.h5: not an HDF5 file dexphase can open", 0), 0u) << e.what();
  }
}

TEST(SignalLogH5, AFlushMakesRowsVisibleToAReaderWhileTheLogIsOpen) {
  SignalLogOptions o;
  o.format = SignalFormat::kHdf5;
  o.poll_period_s = 0.005;
  o.flush_period_s = 0.01;
  SignalLog log(o);
  const int c = log.add_column("i");
  const std::string path = work_dir("live") + "/signals.h5";
  log.open(path);
  for (int i = 0; i < 100; ++i) {
    log.set(c, i);
    ASSERT_TRUE(log.commit());
  }
  // the writer flushes within a flush period and its poll
  H5Table table;
  for (int tries = 0; tries < 400 && table.rows < 100; ++tries) {
    ::usleep(10000);
    table = read_table(path);
  }
  ASSERT_EQ(table.rows, 100u) << "the rows a flush wrote, read while the log is open (SWMR)";
  EXPECT_EQ(table.at(99, 0), 99.0);
  log.close();
}

TEST(SignalLogH5, AnUncreatableFileIsNamed) {
  SignalLogOptions o;
  o.format = SignalFormat::kHdf5;
  SignalLog log(o);
  log.add_column("t");
  try {
    log.open("/nonexistent_dir/signals.h5");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent_dir/signals.h5: cannot create the HDF5 file", 0), 0u)
        << e.what();
  }
  EXPECT_FALSE(log.is_open());
}

TEST(SignalLogH5, AMissingModuleIsNamed) {
  // the module is loaded once per process: in a child of its own, started afresh
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::setenv("DEXPHASE_RECORD_H5_MODULE", "/nonexistent/libdexphase_record_h5.so", 1);
        SignalLogOptions o;
        o.format = SignalFormat::kHdf5;
        SignalLog log(o);
        log.add_column("t");
        try {
          log.open(work_dir("module") + "/signals.h5");
        } catch (const std::runtime_error& e) {
          std::fprintf(stderr, "%s\n", e.what());
          std::exit(3);
        }
        std::exit(0);
      },
      testing::ExitedWithCode(3),
      "signals.h5: HDF5 signal files need the module libdexphase_record_h5.so; tried "
      "/nonexistent/libdexphase_record_h5.so \\(absent\\)");
}

TEST(SignalLog, WaitWhenFullLosesNoRowAndWakesTheWriter) {
  SignalLogOptions o;
  o.capacity_rows = 4;
  o.poll_period_s = 3600.0;  // only a waiting producer wakes the writer
  o.wait_when_full = true;
  SignalLog log(o);
  const int c = log.add_column("i");
  const std::string path = work_dir("wait") + "/s.csv";
  log.open(path);
  for (int i = 0; i < 1000; ++i) {
    log.set(c, i);
    ASSERT_TRUE(log.commit()) << "row " << i;
  }
  log.close();
  EXPECT_EQ(log.dropped(), 0u);
  EXPECT_EQ(log.written(), 1000u);
  std::string expected = "i\n";
  for (int i = 0; i < 1000; ++i) expected += std::to_string(i) + "\n";
  std::FILE* f = std::fopen(path.c_str(), "r");
  ASSERT_NE(f, nullptr);
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
  std::fclose(f);
  EXPECT_EQ(text, expected);
}

// A producer that may wait wakes the writer when the ring is half full, before it is
// full: the rows reach the file although the writer's poll is an hour and no commit waits.
TEST(SignalLog, WaitWhenFullWakesTheWriterAtHalfARing) {
  SignalLogOptions o;
  o.capacity_rows = 64;
  o.poll_period_s = 3600.0;
  o.flush_period_s = 1e-6;  // a drain writes at once
  o.wait_when_full = true;
  SignalLog log(o);
  const int c = log.add_column("i");
  log.open(work_dir("half") + "/s.csv");
  // the writer's first drain, when it starts, then its hour-long sleep
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::uint64_t rows = 0;
  while (rows - log.written() < 32) {  // to half a ring beyond what the writer took
    log.set(c, static_cast<double>(rows++));
    ASSERT_TRUE(log.commit());
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (log.written() < rows && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(log.written(), rows) << "the writer slept through half a ring";
  log.close();
  EXPECT_EQ(log.written(), rows);
}

TEST(SignalLog, RingRowsAreTheRunsAtMost) {
  EXPECT_EQ(signal_ring_rows(2.0, 1000.0, 4096), 2002u);  // the run's ticks, both ends
  EXPECT_EQ(signal_ring_rows(60.0, 1000.0, 4096), 4096u);  // never more than asked
  EXPECT_EQ(signal_ring_rows(0.001, 1000.0, 4096), 3u);
  EXPECT_EQ(signal_ring_rows(0.0, 1000.0, 4096), 4096u);  // unknown duration: the most
  EXPECT_EQ(signal_ring_rows(std::numeric_limits<double>::infinity(), 1000.0, 4096), 4096u);
  EXPECT_EQ(signal_ring_rows(1.0, std::numeric_limits<double>::quiet_NaN(), 4096), 4096u);
}

TEST(SignalLog, FormatNames) {
  EXPECT_STREQ(signal_format_name(SignalFormat::kCsv), "csv");
  EXPECT_STREQ(signal_format_name(SignalFormat::kHdf5), "h5");
}

}  // namespace
}  // namespace dexphase::record
