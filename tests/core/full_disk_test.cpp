// Each of core's writers on a full disk: text/JSON, CSV, the XDMF sidecar and
// figures (PNG + SVG) fail with one line naming the output and the disk, leave
// no temporary, and the earlier file of the same name stays as it was. The
// disk is a small tmpfs (root only, as in CI; skipped elsewhere).
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "piv_file_sample.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/core/plot.hpp"
#include "shearlab/core/xdmf.hpp"
#include "test_util.hpp"

using namespace shearlab;
using namespace shearlab::core;

namespace {

// A small PIV file with `pairs` pairs, for the sidecar to describe.
void write_piv_file(const std::string& path, int pairs) {
  auto w = PivFileWriter::create(path, test::header());
  for (int k = 0; k < pairs; ++k) w.write_pair(k, test::pair(k));
  w.close();
}

struct Writer {
  std::vector<std::string> files;        ///< what it writes, on the disk
  std::function<void(int version)> run;  ///< versions 1 and 2 differ
};

}  // namespace

TEST(CoreFullDisk, EveryWriterFailsWithOneLineNamingItsOutputAndKeepsTheEarlierFile) {
  test::SmallDisk disk;
  if (!disk.ok()) GTEST_SKIP() << disk.why();
  test::TempDir tmp;
  write_piv_file(tmp / "p1.h5", 1);
  write_piv_file(tmp / "p2.h5", 2);
  const std::vector<Writer> writers = {
      {{"t.json"},
       [&](int v) { write_text_atomic(disk / "t.json", "{\"version\": " + std::to_string(v) + "}\n"); }},
      {{"t.csv"},
       [&](int v) {
         CsvTable t;
         t.header = {"a", "b"};
         t.columns = {{1.0, 2.0 * v}, {3.0, 4.0}};
         write_csv(disk / "t.csv", t);
       }},
      {{"p.xdmf"}, [&](int v) { write_piv_xdmf(tmp / ("p" + std::to_string(v) + ".h5"), disk / "p.h5"); }},
      {{"f.png", "f.svg"},
       [&](int v) {
         Figure fig(0.0, 1.0 + v, 0.0, 1.0, 300);
         fig.title("version " + std::to_string(v));
         fig.axes("x", "y");
         fig.save(disk / "f.png");
       }},
  };
  std::vector<std::string> before;
  for (const auto& w : writers) {
    w.run(1);
    for (const auto& f : w.files) before.push_back(test::slurp(disk / f));
  }
  disk.fill_leaving(0);
  std::size_t k = 0;
  for (const auto& w : writers) {
    try {
      w.run(2);
      ADD_FAILURE() << w.files[0] << ": no error on a full disk";
    } catch (const OutputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(w.files[0]), std::string::npos) << m;
      EXPECT_NE(m.find("disk full"), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
      EXPECT_EQ(m.find(".tmp-"), std::string::npos) << "names a temporary: " << m;
    }
    for (const auto& f : w.files) EXPECT_EQ(test::slurp(disk / f), before[k++]) << f << " changed";
    EXPECT_TRUE(disk.temporaries().empty()) << "left behind: " << disk.temporaries().front();
  }
}

// A read-only folder: the HDF5 writer names the file asked for, not the
// temporary it writes first.
TEST(CoreReadOnly, Hdf5CreateNamesThePublishedPathNotItsTemporary) {
  test::SmallDisk disk;
  if (!disk.ok()) GTEST_SKIP() << disk.why();
  ASSERT_TRUE(disk.remount_read_only(true));
  AtomicPath out(disk / "s.h5");
  try {
    H5File::create(out.temp());
    ADD_FAILURE() << "created a file on a read-only disk";
  } catch (const OutputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(disk / "s.h5"), std::string::npos) << m;
    EXPECT_NE(m.find("read-only"), std::string::npos) << m;
    EXPECT_EQ(m.find(".tmp-"), std::string::npos) << m;
  }
}
