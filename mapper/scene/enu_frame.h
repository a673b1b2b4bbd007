#pragma once
// WGS84 <-> local ENU (east, north, up; metres) around a recorded geodetic
// origin, via GeographicLib::LocalCartesian. Or, for CARTESIAN pose priors
// (COLMAP >= 3.10), the user's own metric frame, which has no geodetic
// origin: every geodetic conversion of it is an Error.
#include <Eigen/Core>
#include <string>

namespace deepaat {

class EnuFrame {
 public:
  EnuFrame();  // origin (0, 0, 0)
  EnuFrame(double latitude_deg, double longitude_deg, double altitude_m);
  static EnuFrame Cartesian();
  bool is_cartesian() const { return cartesian_; }

  Eigen::Vector3d origin_wgs84() const;  // (lat, lon, alt)
  Eigen::Vector3d Wgs84ToEnu(const Eigen::Vector3d& lat_lon_alt) const;
  Eigen::Vector3d EnuToWgs84(const Eigen::Vector3d& enu) const;
  Eigen::Vector3d EnuToEcef(const Eigen::Vector3d& enu) const;
  // Rotation taking ENU vectors to ECEF vectors.
  Eigen::Matrix3d EnuToEcefRotation() const;

  // Side file "origin.txt": one line "latitude longitude altitude" (WGS84),
  // or one line starting with CARTESIAN.
  void Write(const std::string& path) const;
  static EnuFrame Read(const std::string& path);

 private:
  void CheckGeodetic() const;

  double lat0_, lon0_, alt0_;
  bool cartesian_ = false;
};

}  // namespace deepaat
