#pragma once
// Point colours as COLMAP: each point's RGB is the mean over its
// observations of the image colour at the keypoint (bilinear), read with
// OpenCV from image_path/<image name>.
//
// The images are decoded on a background thread at the lowest priority
// while the poses are computed, sampling every keypoint: the pipeline
// leaves part of the machine idle (testerarm: 1.6 of 2 cores busy) and
// decoding costs 4-15 ms per image, which otherwise came after the BA.
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"

namespace deepaat {

struct PointColorStats {
  size_t num_images_read = 0;
  size_t num_images_missing = 0;
  std::string first_missing;  // path of the first image that could not be read
};

class PointColorReader {
 public:
  // Starts reading the images of `scene`, which must outlive the reader
  // and stay unchanged.
  PointColorReader(const std::string& image_path, const Scene& scene);
  ~PointColorReader();  // stops the reading if still running
  PointColorReader(const PointColorReader&) = delete;
  PointColorReader& operator=(const PointColorReader&) = delete;

  // Waits for the reading, then sets the colour of every point of `model`
  // seen in a readable image (images of the scene, matched by image_id).
  // Images that cannot be read are skipped; points seen in none keep
  // their colour. One warning line names the first missing image and the
  // count.
  PointColorStats Apply(Reconstruction* model);

 private:
  void ReadImages();

  std::string image_path_;
  const Scene& scene_;
  struct KeypointColor {
    uint8_t b = 0, g = 0, r = 0;
    bool inside = false;  // bilinear sample within the image
  };

  std::unordered_map<uint32_t, size_t> image_index_;  // image_id -> scene index
  // Per scene image, per keypoint; empty if the image was not readable.
  std::vector<std::vector<KeypointColor>> colors_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace deepaat
