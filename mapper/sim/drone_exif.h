#pragma once
// EXIF of a mapping drone's photo, written with exiv2: GPS latitude,
// longitude and altitude (WGS84 degrees / metres, seconds to 1e-4"),
// FocalLength and FocalLengthIn35mmFilm (from which `colmap
// feature_extractor` takes its focal-length prior), make, model, size and
// capture time.
#include <string>

namespace deepaat::sim {

struct DroneExif {
  std::string make;
  std::string model;
  int width = 0, height = 0;
  double focal_length_mm = 0.0;
  int focal_length_35mm = 0;
  double latitude_deg = 0.0, longitude_deg = 0.0, altitude_m = 0.0;
  std::string date_time;  // "YYYY:MM:DD HH:MM:SS"
};

// 35 mm-equivalent focal length as cameras write it: by the diagonal
// (43.27 mm), rounded to whole millimetres.
int FocalLength35mm(double focal_length_px, int width, int height);

// Replaces the EXIF of the JPEG file at `path`; throws deepaat::Error.
void WriteDroneExif(const std::string& path, const DroneExif& exif);

}  // namespace deepaat::sim
