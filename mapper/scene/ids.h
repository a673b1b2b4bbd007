#pragma once
// Ids of the mapper's data, with COLMAP's names (colmap/util/types.h): an
// image's id (the database's and the model's) is not its index into
// Scene::images, nor is a point's id its track's index into Scene::tracks.
#include <cstddef>
#include <cstdint>

namespace deepaat {

using camera_t = uint32_t;
using image_t = uint32_t;
using point3D_t = uint64_t;

// A reconstruction triangulated from the scene's tracks (TriangulateScene)
// names each point after its track: id = track index + 1, so that every
// later stage finds the track of a point without a side table (COLMAP's
// point ids start at 1).
inline point3D_t Point3DIdOfTrack(size_t track_index) {
  return static_cast<point3D_t>(track_index) + 1;
}
inline size_t TrackIndexOfPoint3DId(point3D_t point3D_id) {
  return static_cast<size_t>(point3D_id - 1);
}

}  // namespace deepaat
