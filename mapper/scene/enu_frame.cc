#include "mapper/scene/enu_frame.h"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <string>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

constexpr const char* kCartesianTag = "CARTESIAN";

GeographicLib::LocalCartesian MakeLocalCartesian(double lat, double lon, double alt) {
  return GeographicLib::LocalCartesian(lat, lon, alt, GeographicLib::Geocentric::WGS84());
}

}  // namespace

EnuFrame::EnuFrame() : lat0_(0.0), lon0_(0.0), alt0_(0.0) {}

EnuFrame::EnuFrame(double latitude_deg, double longitude_deg, double altitude_m)
    : lat0_(latitude_deg), lon0_(longitude_deg), alt0_(altitude_m) {
  if (!std::isfinite(lat0_) || !std::isfinite(lon0_) || !std::isfinite(alt0_) ||
      std::abs(lat0_) > 90.0) {
    throw Error("invalid ENU origin (latitude " + std::to_string(lat0_) + ", longitude " +
                std::to_string(lon0_) + ", altitude " + std::to_string(alt0_) + ")");
  }
}

EnuFrame EnuFrame::Cartesian() {
  EnuFrame frame;
  frame.cartesian_ = true;
  return frame;
}

void EnuFrame::CheckGeodetic() const {
  if (cartesian_) {
    throw Error(
        "the model is in the database's CARTESIAN pose-prior frame, which has no "
        "geodetic origin (no WGS84 or ECEF output)");
  }
}

Eigen::Vector3d EnuFrame::origin_wgs84() const { return Eigen::Vector3d(lat0_, lon0_, alt0_); }

Eigen::Vector3d EnuFrame::Wgs84ToEnu(const Eigen::Vector3d& lat_lon_alt) const {
  CheckGeodetic();
  Eigen::Vector3d enu;
  MakeLocalCartesian(lat0_, lon0_, alt0_)
      .Forward(lat_lon_alt.x(), lat_lon_alt.y(), lat_lon_alt.z(), enu.x(), enu.y(), enu.z());
  return enu;
}

Eigen::Vector3d EnuFrame::EnuToWgs84(const Eigen::Vector3d& enu) const {
  CheckGeodetic();
  Eigen::Vector3d lla;
  MakeLocalCartesian(lat0_, lon0_, alt0_)
      .Reverse(enu.x(), enu.y(), enu.z(), lla.x(), lla.y(), lla.z());
  return lla;
}

Eigen::Vector3d EnuFrame::EnuToEcef(const Eigen::Vector3d& enu) const {
  const Eigen::Vector3d lla = EnuToWgs84(enu);
  Eigen::Vector3d ecef;
  GeographicLib::Geocentric::WGS84().Forward(lla.x(), lla.y(), lla.z(), ecef.x(), ecef.y(),
                                             ecef.z());
  return ecef;
}

Eigen::Matrix3d EnuFrame::EnuToEcefRotation() const {
  CheckGeodetic();
  // Columns are the east, north, up unit vectors in ECEF.
  const double lat = lat0_ * M_PI / 180.0;
  const double lon = lon0_ * M_PI / 180.0;
  const double sl = std::sin(lat), cl = std::cos(lat);
  const double so = std::sin(lon), co = std::cos(lon);
  Eigen::Matrix3d R;
  R << -so, -sl * co, cl * co,  //
      co, -sl * so, cl * so,    //
      0.0, cl, sl;
  return R;
}

void EnuFrame::Write(const std::string& path) const {
  std::ofstream file(path);
  if (!file) throw Error("cannot write ENU origin file " + path);
  if (cartesian_) {
    file << kCartesianTag << " (the database's Cartesian pose-prior frame, metres; no geodetic "
         << "origin)\n";
  } else {
    file << std::setprecision(17) << lat0_ << " " << lon0_ << " " << alt0_ << "\n";
  }
  if (!file) throw Error("cannot write ENU origin file " + path);
}

EnuFrame EnuFrame::Read(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw Error("cannot open ENU origin file " + path);
  std::string first;
  file >> first;
  if (first == kCartesianTag) return Cartesian();
  file.clear();
  file.seekg(0);
  double lat, lon, alt;
  if (!(file >> lat >> lon >> alt)) {
    throw Error("ENU origin file " + path +
                " is malformed (expected one line: latitude longitude altitude)");
  }
  return EnuFrame(lat, lon, alt);
}

}  // namespace deepaat
