#include <gtest/gtest.h>

#include <fstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "test_util.hpp"

using namespace shearlab::core;

TEST(NaturalSort, DigitRunsCompareByValue) {
  EXPECT_TRUE(natural_less("frame2.png", "frame10.png"));
  EXPECT_FALSE(natural_less("frame10.png", "frame2.png"));
  EXPECT_TRUE(natural_less("a_001.tif", "a_002.tif"));
  EXPECT_TRUE(natural_less("img9", "img09b"));
}

TEST(ListImages, EmptyFolderIsAnErrorAndOrderIsNatural) {
  shearlab::test::TempDir tmp;
  EXPECT_THROW(list_images(tmp.path()), shearlab::InputError);
  for (auto n : {"f10.png", "f2.png", "notes.txt", "f1.TIF"}) std::ofstream(tmp / n) << "x";
  auto files = list_images(tmp.path());
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(file_name(files[0]), "f1.TIF");
  EXPECT_EQ(file_name(files[2]), "f10.png");
}

TEST(GuardOutput, ExistingFileNeedsForce) {
  shearlab::test::TempDir tmp;
  std::ofstream(tmp / "out.csv") << "x";
  EXPECT_THROW(guard_output(tmp / "out.csv", false), shearlab::OutputError);
  EXPECT_NO_THROW(guard_output(tmp / "out.csv", true));
  EXPECT_NO_THROW(guard_output(tmp / "new/sub/out.csv", false));
  EXPECT_TRUE(is_directory(tmp / "new/sub"));
}

TEST(AtomicPath, UncommittedTempIsRemovedAndFinalUntouched) {
  shearlab::test::TempDir tmp;
  std::string final_path = tmp / "r.txt";
  write_text_atomic(final_path, "old");
  {
    AtomicPath p(final_path);
    std::ofstream(p.temp()) << "half";
  }
  EXPECT_EQ(shearlab::test::slurp(final_path), "old");
  write_text_atomic(final_path, "new");
  EXPECT_EQ(shearlab::test::slurp(final_path), "new");
}

TEST(PublishedPath, NamesTheFinalPathOfAnAtomicTemporaryAndLeavesOtherPathsAlone) {
  shearlab::core::AtomicPath a("/data/run/out.h5");
  EXPECT_EQ(shearlab::core::published_path(a.temp()), "/data/run/out.h5");
  EXPECT_EQ(shearlab::core::published_path("/data/run/out.h5.partial"), "/data/run/out.h5.partial");
  EXPECT_EQ(shearlab::core::published_path("out.h5"), "out.h5");
}
