// HDF5 layer: round trips, provenance, refusal of foreign, newer and truncated files,
// atomic outputs, and CSC groups that h5py + scipy read back.
#include "io/atomic_output.h"
#include "io/error.h"
#include "io/hdf5.h"
#include "io/provenance.h"
#include "io/sha256.h"
#include "tests/support/calculix.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <csignal>
#include <fstream>
#include <iterator>

namespace shimmy::io {
namespace {

SparseMatrix sample_sparse() {
  std::vector<Triplet> t = {{0, 0, 4.0}, {2, 0, -1.0}, {1, 1, 3.5}, {0, 2, -1.0}, {2, 2, 5.0}, {3, 1, 2.0}};
  SparseMatrix a(4, 3);
  a.setFromTriplets(t.begin(), t.end());
  return a;
}

void write_sample(const std::filesystem::path& path, std::int64_t version = 1,
                  const std::string& schema = "shimmy.test") {
  h5::File f = h5::File::create(path);
  {
    h5::Group root = f.root();
    write_provenance(root, {schema, version, "test_io", {}, "a = 1\n"});
    root.write_csc("A", sample_sparse(), "sample");
    Matrix m(2, 3);
    m << 1, 2, 3, 4, 5, 6;
    root.write_matrix("m", m, "(2, 3)");
    root.write_strings("names", {"alpha", "beta"});
  }
  f.close();
}

TEST(Hdf5, RoundTripOfDenseSparseStringsAndProvenance) {
  const auto dir = test::fresh_directory("h5-roundtrip");
  write_sample(dir / "a.h5");
  const h5::File f = h5::File::open(dir / "a.h5");
  const h5::Group root = f.root();
  EXPECT_EQ(check_schema(root, "shimmy.test", 1), 1);
  EXPECT_TRUE(root.string_attribute("created_by").starts_with("test_io "));
  const SparseMatrix a = root.read_csc("A");
  EXPECT_EQ((Matrix(a) - Matrix(sample_sparse())).norm(), 0.0);
  const Matrix m = root.read_matrix("m", 2, 3);
  EXPECT_EQ(m(1, 0), 4.0);
  EXPECT_EQ(m(0, 2), 3.0);
  EXPECT_THROW((void)root.read_matrix("m", 3, 2), InputError);
  EXPECT_EQ(root.read_strings("names"), (std::vector<std::string>{"alpha", "beta"}));
}

TEST(Hdf5, ForeignNewerWrongSchemaAndTruncatedFilesAreRefusedByName) {
  const auto dir = test::fresh_directory("h5-refuse");
  write_sample(dir / "newer.h5", 7);
  write_sample(dir / "other.h5", 1, "shimmy.modes");
  {
    h5::File f = h5::File::create(dir / "foreign.h5");
    f.close();
  }
  { std::ofstream(dir / "text.h5") << "not hdf5"; }
  write_sample(dir / "full.h5");
  const auto size = std::filesystem::file_size(dir / "full.h5");
  std::filesystem::copy_file(dir / "full.h5", dir / "truncated.h5");
  std::filesystem::resize_file(dir / "truncated.h5", size / 2);

  auto message = [&](const std::string& name) -> std::string {
    try {
      const h5::File f = h5::File::open(dir / name);
      const h5::Group root = f.root();
      check_schema(root, "shimmy.test", 1);
      (void)root.read_csc("A");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message("newer.h5").find("version 7 is newer"), std::string::npos) << message("newer.h5");
  EXPECT_NE(message("other.h5").find("has schema 'shimmy.modes', expected 'shimmy.test'"), std::string::npos);
  EXPECT_NE(message("foreign.h5").find("not a shimmy file"), std::string::npos);
  EXPECT_NE(message("text.h5").find("not an HDF5 file"), std::string::npos);
  const std::string truncated = message("truncated.h5");
  EXPECT_FALSE(truncated.empty()) << "a truncated file was read without error";
  EXPECT_NE(truncated.find("truncated.h5"), std::string::npos) << truncated;
}

/// A file with each kind of dataset big enough to be chunked (doubles, integers, a sparse
/// matrix) beside small compact ones and attributes.
void write_large_sample(const std::filesystem::path& path) {
  h5::File f = h5::File::create(path);
  {
    h5::Group root = f.root();
    write_provenance(root, {"shimmy.test", 1, "test_io", {}, "a = 1\n"});
    std::vector<double> x(20000);
    std::vector<std::int64_t> k(20000);
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = std::sin(0.37 * static_cast<double>(i)) * 1e5;
      k[i] = static_cast<std::int64_t>(i * 7 % 1013);
    }
    root.write("x", std::span<const double>(x), {x.size()}, "(n,)", "doubles");
    root.write("k", std::span<const std::int64_t>(k), {k.size()}, "(n,)", "integers");
    std::vector<Triplet> t;
    for (int j = 0; j < 2000; ++j) {
      t.emplace_back(j, j, 4.0 + j);
      t.emplace_back((j + 17) % 2000, j, -1.0 / (1 + j));
    }
    SparseMatrix a(2000, 2000);
    a.setFromTriplets(t.begin(), t.end());
    root.write_csc("A", a, "sparse");
    Matrix m(2, 3);
    m << 1, 2, 3, 4, 5, 6;
    root.write_matrix("m", m, "(2, 3)");
    root.set_attribute("scale", 2.5);
    std::vector<std::string> names(2000);
    for (std::size_t i = 0; i < names.size(); ++i) names[i] = fmt::format("state_{}", i);
    root.write_strings("names", names, "more than a compact dataset holds");
  }
  f.close();
}

/// Everything numeric in a write_large_sample file, read through the readers the stages use.
std::vector<double> read_large_sample(const std::filesystem::path& path) {
  const h5::File f = h5::File::open(path);
  const h5::Group root = f.root();
  check_schema(root, "shimmy.test", 1);
  std::vector<double> all = root.read_doubles("x");
  for (const auto v : root.read_ints("k")) all.push_back(static_cast<double>(v));
  const SparseMatrix a = root.read_csc("A");
  for (Index j = 0; j < a.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(a, j); it; ++it) {
      all.insert(all.end(), {static_cast<double>(it.row()), static_cast<double>(it.col()), it.value()});
    }
  }
  const Matrix m = root.read_matrix("m", 2, 3);
  all.insert(all.end(), m.data(), m.data() + m.size());
  all.push_back(root.double_attribute("scale"));
  all.push_back(static_cast<double>(root.read_strings("names").size()));
  return all;
}

TEST(Hdf5, InputsThatAreNotRegularFilesAreNamedForWhatTheyAreWithoutOpeningThem) {
  // A named pipe as an input had hung in HDF5's open (reading waits for a writer), and a
  // directory had been "not an HDF5 file (foreign or truncated)".
  const auto dir = test::fresh_directory("h5-not-files");
  write_sample(dir / "file.h5");
  std::filesystem::create_directory(dir / "folder.h5");
  ASSERT_EQ(mkfifo((dir / "pipe.h5").c_str(), 0600), 0);
  EXPECT_EQ(not_an_input_file(dir / "file.h5"), "");
  EXPECT_EQ(not_an_input_file(dir / "none.h5"), "no such file");
  EXPECT_EQ(not_an_input_file(dir / "folder.h5"), "a directory, not a file");
  EXPECT_EQ(not_an_input_file(dir / "pipe.h5"), "a FIFO (named pipe), not a regular file");
  auto message = [&](const std::string& name) -> std::string {
    try {
      const h5::File f = h5::File::open(dir / name);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message("pipe.h5").find("pipe.h5: a FIFO (named pipe), not a regular file"), std::string::npos);
  EXPECT_NE(message("folder.h5").find("folder.h5: a directory, not a file"), std::string::npos);
  EXPECT_NE(message("none.h5").find("none.h5: no such file"), std::string::npos);
  EXPECT_EQ(message("file.h5"), "");
}

TEST(AtomicOutput, AnOutputPathThatCannotBeCreatedIsRefusedBeforeAnyWork) {
  // A name past the file system's limit (with the temporary name's extra bytes) had failed
  // only when the file was created, after the work, naming the hidden temporary file.
  const auto dir = test::fresh_directory("output-paths");
  auto message = [](const std::filesystem::path& path) -> std::string {
    try {
      check_output_path(path, "-o");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(dir / "fine.h5"), "");
  const std::string long_name = std::string(240, 'x') + ".h5";
  EXPECT_NE(message(dir / long_name).find("the file name is 243 bytes long; expected at most 231"), std::string::npos);
  EXPECT_NE(message(dir / "none" / "a.h5").find("does not exist (create it first)"), std::string::npos);
}

TEST(Hdf5, DamagedBytesAreRefusedOrChangeNoNumber) {
  // Fletcher-32 on chunked data, values of small datasets in checksummed object headers,
  // and the 1.10 format's metadata checksums: a flipped byte anywhere in the file either
  // makes the read fail, or falls where no value is stored (free space, string text in
  // the global heap). It never changes a number silently.
  const auto dir = test::fresh_directory("h5-damage");
  write_large_sample(dir / "good.h5");
  const std::vector<double> reference = read_large_sample(dir / "good.h5");
  std::string bytes;
  {
    std::ifstream in(dir / "good.h5", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  ASSERT_GT(bytes.size(), 100000u);
  int refused = 0;
  int tried = 0;
  const std::size_t stride = bytes.size() / 1500 + 1;
  for (std::size_t pos = 0; pos < bytes.size(); pos += stride) {
    std::string damaged = bytes;
    damaged[pos] = static_cast<char>(damaged[pos] ^ 0x5a);
    { std::ofstream(dir / "bad.h5", std::ios::binary) << damaged; }
    ++tried;
    try {
      const std::vector<double> values = read_large_sample(dir / "bad.h5");
      ASSERT_EQ(values, reference) << "a flipped byte at offset " << pos << " of " << bytes.size()
                                   << " changed a value without an error";
    } catch (const InputError& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find("bad.h5"), std::string::npos) << e.what();
    }
  }
  // Most of the file is checksummed data: nearly every flip must be noticed.
  EXPECT_GT(refused, tried * 8 / 10) << refused << " of " << tried << " flips refused";
}

TEST(Hdf5, VariableLengthStringsFromOtherWritersAreRefusedUnread) {
  // h5py's default for `f.attrs["schema"] = "shimmy.test"`: a variable-length string, whose
  // text sits in the unchecksummed global heap. Refused by name, never read.
  const auto dir = test::fresh_directory("h5-vlen");
  write_sample(dir / "a.h5");
  {
    const hid_t f = H5Fopen((dir / "a.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    H5Adelete(f, "schema");
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(f, "schema", type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* value = "shimmy.test";
    EXPECT_GE(H5Awrite(attr, type, &value), 0);
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
    H5Fclose(f);
  }
  const h5::File f = h5::File::open(dir / "a.h5");
  try {
    check_schema(f.root(), "shimmy.test", 1);
    ADD_FAILURE() << "a variable-length string was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.h5:/ attribute 'schema': a variable-length string"), std::string::npos)
        << e.what();
  }
}

TEST(Hdf5, FilesInTheFormatWithoutChecksumsAreRefusedBeforeHdf5ParsesThem) {
  // HDF5's default (earliest) format: superblock 0, object headers and B-trees without
  // checksums, whose damaged bytes HDF5 1.10's parser can crash on.
  const auto dir = test::fresh_directory("h5-old-format");
  const hid_t f = H5Fcreate((dir / "old.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Fclose(f);
  try {
    (void)h5::File::open(dir / "old.h5");
    ADD_FAILURE() << "opened";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("old.h5: an HDF5 file in the format before 1.8 (superblock version 0)"),
              std::string::npos)
        << e.what();
  }
  write_sample(dir / "ours.h5");
  EXPECT_NO_THROW((void)h5::File::open(dir / "ours.h5"));
}

TEST(AtomicOutput, NothingIsLeftWhenTheWriterFails) {
  const auto dir = test::fresh_directory("atomic");
  try {
    AtomicOutput out(dir / "result.h5");
    { std::ofstream(out.temp_path()) << "half"; }
    throw std::runtime_error("stage failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  {
    AtomicOutput out(dir / "result.h5");
    { std::ofstream(out.temp_path()) << "whole"; }
    out.commit();
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "result.h5"));
  EXPECT_THROW(AtomicOutput(dir / "missing-dir" / "x.h5"), InputError);
}

TEST(AtomicOutput, AnInterruptRemovesTheTemporaryFileBeingWritten) {
  for (int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig);
    const auto dir = test::fresh_directory("atomic-signal");
    EXPECT_EXIT(
        {
          AtomicOutput out(dir / "result.h5");
          { std::ofstream(out.temp_path()) << "half written"; }
          std::raise(sig);
        },
        ::testing::KilledBySignal(sig), "");
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "debris left after signal " << sig;
  }
}

TEST(Sha256, KnownDigests) {
  EXPECT_EQ(sha256_bytes(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_bytes("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // FIPS 180-2's long message, a million 'a', read from a file in several buffers.
  const auto dir = test::fresh_directory("sha256");
  { std::ofstream(dir / "a.bin", std::ios::binary) << std::string(1000000, 'a'); }
  EXPECT_EQ(sha256_file(dir / "a.bin"), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_THROW((void)sha256_file(dir / "missing.bin"), InputError);
}

TEST(Hdf5, CscGroupsReadBackWithH5pyAndScipy) {
  const std::string python = SHIMMY_SYSTEM_PYTHON;
  if (python.empty() || test::run(python + " -c 'import h5py, scipy.sparse' 2>/dev/null") != 0) {
    GTEST_SKIP() << "Debian python3-h5py / python3-scipy not installed";
  }
  const auto dir = test::fresh_directory("h5py");
  write_sample(dir / "a.h5");
  const std::string script = fmt::format(
      "import h5py, numpy as np, scipy.sparse as sp\n"
      "f = h5py.File('{}', 'r')\n"
      "g = f['A']\n"
      "a = sp.csc_matrix((g['data'][:], g['indices'][:], g['indptr'][:]), shape=tuple(g['shape'][:]))\n"
      "ref = np.array([[4, 0, -1], [0, 3.5, 0], [-1, 0, 5], [0, 2, 0]])\n"
      "assert np.array_equal(a.toarray(), ref), a.toarray()\n"
      "assert f['m'][1, 0] == 4 and f['m'].attrs['order'].decode() == 'C'\n"
      "assert f.attrs['schema'].decode() == 'shimmy.test'\n"
      "assert [s.decode() for s in f['names'][:]] == ['alpha', 'beta']\n",
      (dir / "a.h5").string());
  { std::ofstream(dir / "check.py") << script; }
  EXPECT_EQ(test::run(python + " " + (dir / "check.py").string()), 0);
}

}  // namespace
}  // namespace shimmy::io
