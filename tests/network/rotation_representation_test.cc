// The rotation output of the pose decoder (network/rotation_representation.h):
// the 6-D representation round-trips, Gram-Schmidt makes a rotation of any
// two independent columns, and over a full turn of heading of a nadir camera
// the 6-D values move continuously while the quaternion flips sign (the
// reason for the option); names and their one-line error.
#include "network/rotation_representation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "colmap_ext/geometry/pose.h"
#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

// World (ENU) -> camera of a camera looking down with the image top towards
// heading_deg (clockwise from north), tilted by tilt_deg about the image's
// horizontal axis. Camera axes: x right, y down the image, z viewing.
Eigen::Matrix3d NadirCamera(double heading_deg, double tilt_deg) {
  const double heading = heading_deg * M_PI / 180;
  const Eigen::Vector3d up_in_image(std::sin(heading), std::cos(heading), 0);
  Eigen::Matrix3d camera_to_world;
  camera_to_world.col(1) = -up_in_image;
  camera_to_world.col(2) = -Eigen::Vector3d::UnitZ();
  camera_to_world.col(0) = camera_to_world.col(1).cross(camera_to_world.col(2));
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(tilt_deg * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return (camera_to_world * tilt).transpose();
}

// COLMAP's convention: unit (w, x, y, z) with w >= 0.
Eigen::Vector4d CanonicalQuaternion(const Eigen::Matrix3d& rotation) {
  const Eigen::Quaterniond q(rotation);
  Eigen::Vector4d qvec(q.w(), q.x(), q.y(), q.z());
  return qvec[0] < 0 ? Eigen::Vector4d(-qvec) : qvec;
}

TEST(RotationRepresentation, SixDRoundTripsEveryRotation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix3d rotation =
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng))
            .normalized()
            .toRotationMatrix();
    const Eigen::Matrix3d back = RotationFromSixD(SixDFromRotation(rotation));
    ASSERT_LT((back - rotation).norm(), 1e-12) << i;
  }
  for (const double heading : {0.0, 90.0, 179.9, 180.0, 270.0}) {
    const Eigen::Matrix3d rotation = NadirCamera(heading, 0);
    EXPECT_LT((RotationFromSixD(SixDFromRotation(rotation)) - rotation).norm(), 1e-12);
  }
}

TEST(RotationRepresentation, GramSchmidtMakesARotationOfAnyTwoColumns) {
  std::mt19937 rng(8);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 1000; ++i) {
    SixD values;
    for (int k = 0; k < 6; ++k) values[k] = 3 * normal(rng);
    const Eigen::Matrix3d rotation = RotationFromSixD(values);
    ASSERT_LT((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    ASSERT_NEAR(rotation.determinant(), 1.0, 1e-12);
    // The first column keeps its direction; the second stays in their plane.
    EXPECT_LT((rotation.col(0) - values.head<3>().normalized()).norm(), 1e-12);
    EXPECT_NEAR(rotation.col(2).dot(values.tail<3>()), 0.0, 1e-9);
  }
  // Scaled columns (as an untrained head outputs) give the same rotation.
  const Eigen::Matrix3d rotation = NadirCamera(33, 5);
  SixD scaled = SixDFromRotation(rotation);
  scaled.head<3>() *= 4.0;
  scaled.tail<3>() = 0.3 * scaled.tail<3>() + 0.2 * scaled.head<3>();
  EXPECT_LT((RotationFromSixD(scaled) - rotation).norm(), 1e-12);
}

// Over a full turn of heading in 0.1 deg steps: the largest change of the
// output between neighbouring headings, and how far the decoded 6-D output
// is from the camera's rotation.
TEST(RotationRepresentation, SixDIsContinuousOverAFullTurnWhereTheQuaternionFlips) {
  constexpr int kSteps = 3600;
  for (const double tilt : {0.0, 3.0, 15.0}) {
    SCOPED_TRACE("tilt " + std::to_string(tilt) + " deg");
    double max_six_d_step = 0, max_canonical_step = 0, max_decode_error = 0;
    Eigen::Vector4d continuous = CanonicalQuaternion(NadirCamera(0, tilt));
    const Eigen::Vector4d first = continuous;
    for (int k = 1; k <= kSteps; ++k) {
      const Eigen::Matrix3d before = NadirCamera(360.0 * (k - 1) / kSteps, tilt);
      const Eigen::Matrix3d after = NadirCamera(360.0 * k / kSteps, tilt);
      max_six_d_step =
          std::max(max_six_d_step, (SixDFromRotation(after) - SixDFromRotation(before)).norm());
      max_canonical_step = std::max(
          max_canonical_step, (CanonicalQuaternion(after) - CanonicalQuaternion(before)).norm());
      max_decode_error =
          std::max(max_decode_error, (RotationFromSixD(SixDFromRotation(after)) - after).norm());
      // The quaternion followed continuously (the sign closer to the last).
      const Eigen::Vector4d q = CanonicalQuaternion(after);
      continuous = (q - continuous).norm() < (q + continuous).norm() ? q : Eigen::Vector4d(-q);
    }
    std::printf(
        "tilt %4.1f deg: largest step per 0.1 deg of heading: 6-D %.5f, quaternion "
        "(w >= 0) %.3f; continuous quaternion after a full turn . first = %.6f\n",
        tilt, max_six_d_step, max_canonical_step, continuous.dot(first));
    // 0.1 deg moves two unit columns by 2 sin(0.05 deg) each: 0.00247 in all.
    EXPECT_LT(max_six_d_step, 0.003);
    EXPECT_LT(max_decode_error, 1e-12);
    EXPECT_LT(
        (SixDFromRotation(NadirCamera(360, tilt)) - SixDFromRotation(NadirCamera(0, tilt))).norm(),
        1e-12);
    // The quaternion comes back negated after one turn, so the w >= 0 one
    // must jump somewhere (a flip: |q - (-q)| = 2 near w = 0).
    EXPECT_NEAR(continuous.dot(first), -1.0, 1e-9);
    EXPECT_GT(max_canonical_step, 1.0);
  }
}

TEST(RotationRepresentation, NetworkOutputOfEitherKind) {
  const Eigen::Matrix3d rotation = NadirCamera(123, 7);
  const Eigen::Vector4d q = CanonicalQuaternion(rotation);
  const float quaternion[4] = {static_cast<float>(-2 * q[0]), static_cast<float>(-2 * q[1]),
                               static_cast<float>(-2 * q[2]), static_cast<float>(-2 * q[3])};
  EXPECT_LT(RotationAngleDeg(RotationFromNetworkOutput(RotationOutput::kQuaternion, quaternion),
                             rotation),
            1e-4);
  const SixD six = SixDFromRotation(rotation);
  float values[6];
  for (int k = 0; k < 6; ++k) values[k] = static_cast<float>(1.5 * six[k]);
  EXPECT_LT(RotationAngleDeg(RotationFromNetworkOutput(RotationOutput::kSixD, values), rotation),
            1e-4);
}

TEST(RotationRepresentation, NamesAndTheirError) {
  for (const RotationOutput output : {RotationOutput::kQuaternion, RotationOutput::kSixD}) {
    EXPECT_EQ(RotationOutputFromName(RotationOutputName(output), "f"), output);
  }
  EXPECT_EQ(RotationOutputSize(RotationOutput::kQuaternion), 4);
  EXPECT_EQ(RotationOutputSize(RotationOutput::kSixD), 6);
  try {
    RotationOutputFromName("euler", "/tmp/x.weights");
    FAIL() << "no error for 'euler'";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("/tmp/x.weights"), std::string::npos) << message;
    EXPECT_NE(message.find("'euler'"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace deepaat
