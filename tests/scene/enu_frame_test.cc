#include "mapper/scene/enu_frame.h"

#include <gtest/gtest.h>

#include <fstream>

#include "colmap_ext/util/error.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

constexpr double kWgs84A = 6378137.0;

TEST(EnuFrameTest, KnownValuesAtTheEquator) {
  const EnuFrame frame(0.0, 0.0, 0.0);
  // The origin on the equator / Greenwich meridian is (a, 0, 0) in ECEF.
  const Eigen::Vector3d ecef = frame.EnuToEcef(Eigen::Vector3d::Zero());
  EXPECT_NEAR(ecef.x(), kWgs84A, 1e-6);
  EXPECT_NEAR(ecef.y(), 0.0, 1e-6);
  EXPECT_NEAR(ecef.z(), 0.0, 1e-6);
  // 100 m up is 100 m further out along x.
  EXPECT_NEAR(frame.EnuToEcef(Eigen::Vector3d(0, 0, 100)).x(), kWgs84A + 100.0, 1e-6);
  // 0.001 deg of longitude at the equator: a * 1e-3 * pi / 180 east (chord
  // length; the point drops below the tangent plane by ~ e^2 / (2a)).
  const Eigen::Vector3d east = frame.Wgs84ToEnu(Eigen::Vector3d(0.0, 0.001, 0.0));
  const double arc = kWgs84A * 0.001 * M_PI / 180.0;
  EXPECT_NEAR(east.x(), arc, 1e-3);
  EXPECT_NEAR(east.y(), 0.0, 1e-9);
  EXPECT_NEAR(east.z(), -arc * arc / (2 * kWgs84A), 1e-4);
  // North is along ECEF +z at the equator.
  const Eigen::Matrix3d R = frame.EnuToEcefRotation();
  EXPECT_LT((R.col(0) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  EXPECT_LT((R.col(1) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
  EXPECT_LT((R.col(2) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
}

TEST(EnuFrameTest, RoundTripsAtASurveySite) {
  // Toledo, Ohio (odm_test_data) at survey altitude.
  const EnuFrame frame(41.6528, -83.5379, 180.0);
  EXPECT_EQ(frame.origin_wgs84(), Eigen::Vector3d(41.6528, -83.5379, 180.0));
  EXPECT_LT(frame.Wgs84ToEnu(frame.origin_wgs84()).norm(), 1e-9);
  const Eigen::Vector3d lla(41.6551, -83.5340, 305.5);
  const Eigen::Vector3d enu = frame.Wgs84ToEnu(lla);
  EXPECT_GT(enu.x(), 300.0);  // east of the origin
  EXPECT_GT(enu.y(), 200.0);  // north
  const Eigen::Vector3d back = frame.EnuToWgs84(enu);
  EXPECT_NEAR(back.x(), lla.x(), 1e-10);
  EXPECT_NEAR(back.y(), lla.y(), 1e-10);
  EXPECT_NEAR(back.z(), lla.z(), 1e-6);
  // ENU differences map to ECEF differences through the rotation (exactly
  // at the origin's tangent plane).
  const Eigen::Vector3d small(3.0, -2.0, 1.0);
  const Eigen::Vector3d delta = frame.EnuToEcef(small) - frame.EnuToEcef(Eigen::Vector3d::Zero());
  EXPECT_LT((delta - frame.EnuToEcefRotation() * small).norm(), 1e-5);
  const Eigen::Matrix3d R = frame.EnuToEcefRotation();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(EnuFrameTest, OriginFileRoundTrip) {
  test::TempDir dir;
  const EnuFrame frame(-33.123456789012, 151.98765432109, 42.125);
  frame.Write(dir / "origin.txt");
  const EnuFrame read = EnuFrame::Read(dir / "origin.txt");
  EXPECT_EQ(read.origin_wgs84(), frame.origin_wgs84());
  {
    std::ofstream file(dir / "bad.txt");
    file << "not a number\n";
  }
  EXPECT_THROW(EnuFrame::Read(dir / "bad.txt"), Error);
  EXPECT_THROW(EnuFrame::Read(dir / "missing.txt"), Error);
  EXPECT_THROW(EnuFrame(95.0, 0.0, 0.0), Error);
}

}  // namespace
}  // namespace deepaat
