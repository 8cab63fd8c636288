#include <gtest/gtest.h>

#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"
#include "test_util.hpp"

using shearlab::core::H5File;

TEST(Hdf5, RoundTripsDatasetsAttributesAndTables) {
  shearlab::test::TempDir tmp;
  std::string path = tmp / "t.h5";
  {
    auto f = H5File::create(path);
    f.stamp_root("shearlab.test", 1, "{}");
    std::vector<double> big(10000);
    for (std::size_t k = 0; k < big.size(); ++k) big[k] = 0.5 * k;
    f.write("/g/h/big", big, {100, 100});
    f.write("/names", std::vector<std::string>{"a.png", "b.png"});
    f.set_attr("/g/h/big", "units", "px");
    f.set_attr("/g", "dt_s", 0.25);
    f.append_rows("/series", {1, 2, 3, 4, 5, 6}, 3);
    f.append_rows("/series", {7, 8, 9}, 3);
  }
  auto f = H5File::open(path);
  f.require_schema("shearlab.test", 1);
  std::vector<std::size_t> dims;
  auto big = f.read_double("/g/h/big", &dims);
  ASSERT_EQ(dims, (std::vector<std::size_t>{100, 100}));
  EXPECT_DOUBLE_EQ(big[9999], 0.5 * 9999);
  EXPECT_EQ(f.read_strings("/names"), (std::vector<std::string>{"a.png", "b.png"}));
  EXPECT_EQ(f.attr_string("/g/h/big", "units"), "px");
  EXPECT_DOUBLE_EQ(f.attr_double("/g", "dt_s"), 0.25);
  auto series = f.read_double("/series", &dims);
  EXPECT_EQ(dims, (std::vector<std::size_t>{3, 3}));
  EXPECT_DOUBLE_EQ(series[8], 9);
  EXPECT_TRUE(f.exists("/g/h"));
  EXPECT_FALSE(f.exists("/g/x/y"));
  EXPECT_EQ(f.list("/g"), (std::vector<std::string>{"h"}));
}

TEST(Hdf5, WrongSchemaOrMissingFileIsAnInputError) {
  shearlab::test::TempDir tmp;
  EXPECT_THROW(H5File::open(tmp / "missing.h5"), shearlab::InputError);
  {
    auto f = H5File::create(tmp / "a.h5");
    f.stamp_root("shearlab.other", 1, "{}");
  }
  auto f = H5File::open(tmp / "a.h5");
  EXPECT_THROW(f.require_schema("shearlab.piv", 1), shearlab::InputError);
}
