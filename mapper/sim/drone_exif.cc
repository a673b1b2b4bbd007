#include "mapper/sim/drone_exif.h"

#include <cmath>
#include <cstdint>
#include <exiv2/exiv2.hpp>
#include <mutex>

#include "colmap_ext/util/error.h"

namespace deepaat::sim {
namespace {

// degrees -> "d/1 m/1 s*10000/10000" as GPS receivers write it.
Exiv2::URationalValue DegreesMinutesSeconds(double degrees) {
  degrees = std::abs(degrees);
  int64_t tenth_millis = std::llround(degrees * 3600.0 * 10000.0);  // 1e-4 arc seconds
  const int64_t d = tenth_millis / (3600LL * 10000);
  tenth_millis -= d * 3600LL * 10000;
  const int64_t m = tenth_millis / (60LL * 10000);
  tenth_millis -= m * 60LL * 10000;
  Exiv2::URationalValue value;
  value.value_.emplace_back(static_cast<uint32_t>(d), 1u);
  value.value_.emplace_back(static_cast<uint32_t>(m), 1u);
  value.value_.emplace_back(static_cast<uint32_t>(tenth_millis), 10000u);
  return value;
}

Exiv2::URationalValue Rational(double x, uint32_t denominator) {
  Exiv2::URationalValue value;
  value.value_.emplace_back(static_cast<uint32_t>(std::llround(std::abs(x) * denominator)),
                            denominator);
  return value;
}

}  // namespace

int FocalLength35mm(double focal_length_px, int width, int height) {
  const double diagonal_px = std::hypot(static_cast<double>(width), static_cast<double>(height));
  return static_cast<int>(std::lround(focal_length_px / diagonal_px * 43.2666));
}

void WriteDroneExif(const std::string& path, const DroneExif& exif) {
  // exiv2 0.27 keeps global state (error handler, XMP parser): one writer at a time.
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  try {
    auto image = Exiv2::ImageFactory::open(path);
    Exiv2::ExifData data;
    data["Exif.Image.Make"] = exif.make;
    data["Exif.Image.Model"] = exif.model;
    data["Exif.Image.Orientation"] = uint16_t(1);
    data["Exif.Image.Software"] = "deepaat simulate";
    data["Exif.Image.DateTime"] = exif.date_time;
    data["Exif.Photo.DateTimeOriginal"] = exif.date_time;
    data["Exif.Photo.PixelXDimension"] = uint32_t(exif.width);
    data["Exif.Photo.PixelYDimension"] = uint32_t(exif.height);
    data["Exif.Photo.FocalLength"] = Rational(exif.focal_length_mm, 100);
    data["Exif.Photo.FocalLengthIn35mmFilm"] = uint16_t(exif.focal_length_35mm);
    Exiv2::Value::AutoPtr version = Exiv2::Value::create(Exiv2::unsignedByte);
    version->read("2 3 0 0");
    data.add(Exiv2::ExifKey("Exif.GPSInfo.GPSVersionID"), version.get());
    data["Exif.GPSInfo.GPSLatitudeRef"] = exif.latitude_deg >= 0 ? "N" : "S";
    data["Exif.GPSInfo.GPSLatitude"] = DegreesMinutesSeconds(exif.latitude_deg);
    data["Exif.GPSInfo.GPSLongitudeRef"] = exif.longitude_deg >= 0 ? "E" : "W";
    data["Exif.GPSInfo.GPSLongitude"] = DegreesMinutesSeconds(exif.longitude_deg);
    data["Exif.GPSInfo.GPSAltitudeRef"] = uint8_t(exif.altitude_m >= 0 ? 0 : 1);
    data["Exif.GPSInfo.GPSAltitude"] = Rational(exif.altitude_m, 1000);
    image->setExifData(data);
    image->writeMetadata();
  } catch (const Exiv2::AnyError& error) {
    throw Error("cannot write the EXIF of " + path + ": " + error.what());
  }
}

}  // namespace deepaat::sim
