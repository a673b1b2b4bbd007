#include "mapper/io/sparse_model_conversion.h"

#include <Eigen/Geometry>

#include "colmap_ext/model_io.h"

namespace deepaat {

Reconstruction FromSparseModel(const SparseModel& model) {
  Reconstruction reconstruction;
  reconstruction.cameras = model.cameras;
  reconstruction.images.reserve(model.images.size());
  for (const ModelImage& model_image : model.images) {
    Image image;
    image.image_id = model_image.image_id;
    const Eigen::Vector4d& qvec = model_image.qvec;  // (w, x, y, z)
    image.cam_from_world =
        Rigid3d(Eigen::Quaterniond(qvec(0), qvec(1), qvec(2), qvec(3)), model_image.tvec);
    image.camera_id = model_image.camera_id;
    image.name = model_image.name;
    image.points2D.reserve(model_image.points2D.size());
    for (const ModelPoint2D& point : model_image.points2D) {
      image.points2D.push_back({point.xy, point.point3D_id});
    }
    image.frame_id = model_image.frame_id;
    image.rig_id = model_image.rig_id;
    reconstruction.images.push_back(std::move(image));
  }
  reconstruction.points3D.reserve(model.points3D.size());
  for (const ModelPoint3D& model_point : model.points3D) {
    Point3D point;
    point.point3D_id = model_point.point3D_id;
    point.xyz = model_point.xyz;
    point.rgb = model_point.rgb;
    point.error = model_point.error;
    point.track = model_point.track;
    reconstruction.points3D.push_back(std::move(point));
  }
  reconstruction.rigs_and_frames = model.rigs_and_frames;
  reconstruction.RebuildIndex();
  return reconstruction;
}

SparseModel ToSparseModel(const Reconstruction& reconstruction) {
  SparseModel model;
  model.cameras = reconstruction.cameras;
  model.images.reserve(reconstruction.images.size());
  for (const Image& image : reconstruction.images) {
    ModelImage model_image;
    model_image.image_id = image.image_id;
    const Eigen::Quaterniond& q = image.cam_from_world.rotation;
    model_image.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    model_image.tvec = image.cam_from_world.translation;
    model_image.camera_id = image.camera_id;
    model_image.name = image.name;
    model_image.points2D.reserve(image.points2D.size());
    for (const Point2D& point : image.points2D) {
      ModelPoint2D model_point;
      model_point.xy = point.xy;
      model_point.point3D_id = point.point3D_id;
      model_image.points2D.push_back(model_point);
    }
    model_image.frame_id = image.frame_id;
    model_image.rig_id = image.rig_id;
    model.images.push_back(std::move(model_image));
  }
  model.points3D.reserve(reconstruction.points3D.size());
  for (const Point3D& point : reconstruction.points3D) {
    ModelPoint3D model_point;
    model_point.point3D_id = point.point3D_id;
    model_point.xyz = point.xyz;
    model_point.rgb = point.rgb;
    model_point.error = point.error;
    model_point.track = point.track;
    model.points3D.push_back(std::move(model_point));
  }
  model.rigs_and_frames = reconstruction.rigs_and_frames;
  model.RebuildIndex();
  return model;
}

Reconstruction ReadReconstruction(const std::string& dir) {
  return FromSparseModel(ReadModel(dir));
}

}  // namespace deepaat
