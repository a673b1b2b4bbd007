#pragma once
// Creates a COLMAP 3.8 database (the schema of `colmap database_creator`)
// and fills it. Used by the simulator and by tests; never by the mapper.
#include <string>

#include "colmap_ext/database.h"

namespace deepaat {

class DatabaseWriter {
 public:
  // Creates `path` (throws deepaat::Error if it already exists or cannot be
  // created). All writes happen in one transaction committed by Commit().
  // The file is filled under a temporary sibling name; Commit() closes it and
  // renames it to `path` (no writes after that). Without Commit() nothing is
  // left behind.
  explicit DatabaseWriter(const std::string& path);
  ~DatabaseWriter();
  DatabaseWriter(const DatabaseWriter&) = delete;
  DatabaseWriter& operator=(const DatabaseWriter&) = delete;

  // camera.camera_id / image.image_id must be set (>= 1) by the caller.
  void WriteCamera(const Camera& camera);
  // A WGS84 position_prior is written to prior_tx/ty/tz (3.8 layout).
  void WriteImage(const DatabaseImage& image);
  void WriteKeypoints(uint32_t image_id, const FeatureKeypoints& keypoints);
  void WriteDescriptors(uint32_t image_id, const FeatureDescriptors& descriptors);
  void WriteMatches(uint32_t image_id1, uint32_t image_id2, const FeatureMatches& matches);
  void WriteTwoViewGeometry(const TwoViewGeometry& geometry);
  void Commit();

 private:
  void CheckOpen() const;

  std::string path_;
  sqlite3* db_ = nullptr;
};

}  // namespace deepaat
