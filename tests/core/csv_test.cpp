#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "test_util.hpp"

using namespace shearlab::core;

TEST(FieldCsv, RoundTripsARegularGridInAnyRowOrder) {
  shearlab::test::TempDir tmp;
  std::ofstream(tmp / "f.csv") << "x,y,u,v\n1,0,0.5,0\n0,0,0.25,0\n0,2,nan,1\n1,2,1,1\n";
  VectorField f = read_field_csv(tmp / "f.csv");
  ASSERT_EQ(f.nx(), 2u);
  ASSERT_EQ(f.ny(), 2u);
  EXPECT_DOUBLE_EQ(f.u[f.index(0, 0)], 0.25);
  EXPECT_EQ(f.valid[f.index(1, 0)], 0);
  write_field_csv(tmp / "g.csv", f);
  VectorField g = read_field_csv(tmp / "g.csv");
  EXPECT_DOUBLE_EQ(g.u[g.index(1, 1)], 1.0);
  EXPECT_EQ(g.valid[g.index(1, 0)], 0);
}

TEST(FieldCsv, MissingNodeOrUnevenSpacingIsAnError) {
  shearlab::test::TempDir tmp;
  std::ofstream(tmp / "a.csv") << "x,y,u,v\n0,0,0,0\n1,0,0,0\n0,1,0,0\n";
  EXPECT_THROW(read_field_csv(tmp / "a.csv"), shearlab::InputError);
  std::ofstream(tmp / "b.csv") << "x,y,u,v\n0,0,0,0\n1,0,0,0\n3,0,0,0\n";
  EXPECT_THROW(read_field_csv(tmp / "b.csv"), shearlab::InputError);
  std::ofstream(tmp / "c.csv") << "x,y,u\n0,0,0\n";
  EXPECT_THROW(read_field_csv(tmp / "c.csv"), shearlab::InputError);
  std::ofstream(tmp / "d.csv") << "x,y,u,v\n0,0,0\n";
  EXPECT_THROW(read_field_csv(tmp / "d.csv"), shearlab::InputError);
}
