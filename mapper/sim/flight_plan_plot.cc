#include "mapper/sim/flight_plan_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "colmap_ext/util/error.h"

namespace deepaat::sim {
namespace {

// Ground point a pixel of an image looks at (ray cut with the mean terrain).
Eigen::Vector2d GroundHit(const SimulatedSurvey& survey, size_t image_index, double px, double py) {
  const CameraPose& pose = survey.images[image_index].pose;
  const Eigen::Vector3d center = pose.Center();
  const Eigen::Vector2d normalized = survey.camera.ImageToCam(Eigen::Vector2d(px, py));
  const Eigen::Vector3d ray = pose.R.transpose() * normalized.homogeneous();
  const double range = 5.0 * survey.options.flight.altitude_agl_m;
  double lambda =
      ray.z() < -1e-6 ? (survey.terrain.MeanGroundHeight() - center.z()) / ray.z() : 1e30;
  lambda = std::min(lambda, range / std::max(1e-9, ray.head<2>().norm()));
  return (center + lambda * ray).head<2>();
}

// Maps (east, north) to pixels of a north-up picture of the terrain's extent.
struct PlotFrame {
  PlotFrame(const Eigen::AlignedBox2d& extent_in, int max_size_px)
      : extent(extent_in),
        scale(max_size_px / std::max(extent.sizes().x(), extent.sizes().y())),
        width(std::max(1, static_cast<int>(extent.sizes().x() * scale))),
        height(std::max(1, static_cast<int>(extent.sizes().y() * scale))) {}
  cv::Point ToPixel(const Eigen::Vector2d& xy) const {
    return cv::Point(static_cast<int>((xy.x() - extent.min().x()) * scale),
                     static_cast<int>((extent.max().y() - xy.y()) * scale));
  }
  Eigen::AlignedBox2d extent;
  double scale;  // px per m
  int width, height;
};

// Hypsometric tint (green lowland to brown hills), hillshade from the
// north-west (relief exaggerated 3x) and 5 m contour lines.
cv::Mat ShadedTerrain(const Terrain& terrain, const PlotFrame& frame) {
  const Eigen::AlignedBox2d& extent = frame.extent;
  const double scale = frame.scale;
  cv::Mat image(frame.height, frame.width, CV_8UC3);
  const double range = std::max(1e-6, terrain.MaxHeight() - terrain.MinHeight());
  const Eigen::Vector3d light = Eigen::Vector3d(-1, 1, 1.5).normalized();
  const double step = 1.0 / scale;
  const double contour_m = 5.0;
  for (int r = 0; r < frame.height; ++r) {
    for (int c = 0; c < frame.width; ++c) {
      const double e = extent.min().x() + (c + 0.5) / scale;
      const double n = extent.max().y() - (r + 0.5) / scale;
      const double h = terrain.GroundHeight(e, n);
      const double h_east = terrain.GroundHeight(e + step, n);
      const double h_south = terrain.GroundHeight(e, n - step);
      const Eigen::Vector3d normal =
          Eigen::Vector3d(3 * (terrain.GroundHeight(e - step, n) - h_east),
                          3 * (h_south - terrain.GroundHeight(e, n + step)), 2 * step)
              .normalized();
      double shade = 0.6 + 0.5 * (normal.dot(light) - light.z());
      if (std::floor(h / contour_m) != std::floor(h_east / contour_m) ||
          std::floor(h / contour_m) != std::floor(h_south / contour_m)) {
        shade *= 0.75;
      }
      const double a = std::clamp((h - terrain.MinHeight()) / range, 0.0, 1.0);
      const cv::Vec3d low(70, 150, 90), high(90, 140, 175);  // BGR
      const cv::Vec3d color = (1 - a) * low + a * high;
      image.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(color[0] * shade),
                                            cv::saturate_cast<uchar>(color[1] * shade),
                                            cv::saturate_cast<uchar>(color[2] * shade));
    }
  }
  return image;
}

void DrawBuildings(const Terrain& terrain, const PlotFrame& frame, cv::Mat* image) {
  for (const Building& b : terrain.buildings()) {
    std::vector<cv::Point> corners;
    for (const auto& s : {Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1), Eigen::Vector2d(-1, -1),
                          Eigen::Vector2d(1, -1)}) {
      corners.push_back(frame.ToPixel(b.ToWorld(s.cwiseProduct(b.half_size))));
    }
    cv::fillConvexPoly(*image, corners, cv::Scalar(80, 80, 150), cv::LINE_AA);
    cv::polylines(*image, corners, true, cv::Scalar(30, 30, 60), 1, cv::LINE_AA);
  }
}

// Footprints, translucent (every k-th image so that the picture stays readable).
void DrawFootprints(const SimulatedSurvey& survey, const PlotFrame& frame, cv::Mat* image) {
  cv::Mat overlay = image->clone();
  const size_t every = std::max<size_t>(1, survey.images.size() / 150);
  for (size_t i = 0; i < survey.images.size(); i += every) {
    const double w = survey.camera.width, h = survey.camera.height;
    std::vector<cv::Point> corners = {
        frame.ToPixel(GroundHit(survey, i, 0, 0)), frame.ToPixel(GroundHit(survey, i, w, 0)),
        frame.ToPixel(GroundHit(survey, i, w, h)), frame.ToPixel(GroundHit(survey, i, 0, h))};
    cv::polylines(overlay, corners, true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  cv::addWeighted(overlay, 0.45, *image, 0.55, 0.0, *image);
}

// Flight lines in capture order (blue; crossing grid magenta), exposures as
// dots, the first one ringed red.
void DrawFlightLines(const SimulatedSurvey& survey, const PlotFrame& frame, cv::Mat* image) {
  for (size_t i = 0; i < survey.images.size(); ++i) {
    const SimulatedImage& current = survey.images[i];
    const cv::Scalar color =
        current.plan.grid == 0 ? cv::Scalar(200, 80, 20) : cv::Scalar(180, 40, 200);
    const cv::Point p = frame.ToPixel(current.pose.Center().head<2>());
    if (i > 0 && survey.images[i - 1].plan.flight == current.plan.flight) {
      cv::line(*image, frame.ToPixel(survey.images[i - 1].pose.Center().head<2>()), p, color, 1,
               cv::LINE_AA);
    }
    cv::circle(*image, p, 2, color, cv::FILLED, cv::LINE_AA);
  }
  cv::circle(*image, frame.ToPixel(survey.images.front().pose.Center().head<2>()), 6,
             cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
}

void DrawScaleBarAndCaption(const SimulatedSurvey& survey, const PlotFrame& frame, cv::Mat* image) {
  const double bar_m = std::pow(10.0, std::floor(std::log10(frame.extent.sizes().x() / 4)));
  const cv::Point bar0(15, frame.height - 15),
      bar1(15 + static_cast<int>(bar_m * frame.scale), frame.height - 15);
  cv::line(*image, bar0, bar1, cv::Scalar(255, 255, 255), 3);
  char text[256];
  std::snprintf(text, sizeof(text), "%.0f m", bar_m);
  cv::putText(*image, text, bar0 + cv::Point(0, -8), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  const FlightOptions& flight = survey.options.flight;
  std::snprintf(text, sizeof(text), "%zu images, %.0f m AGL, overlap %.0f/%.0f %%, GSD %.1f cm",
                survey.images.size(), flight.altitude_agl_m, 100 * flight.forward_overlap,
                100 * flight.side_overlap, 100 * flight.altitude_agl_m / survey.camera.params[0]);
  cv::putText(*image, text, cv::Point(10, 22), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0),
              3, cv::LINE_AA);
  cv::putText(*image, text, cv::Point(10, 22), cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace

void WriteFlightPlanImage(const SimulatedSurvey& survey, const std::string& path, int max_size_px) {
  const PlotFrame frame(survey.terrain.extent(), max_size_px);
  cv::Mat image = ShadedTerrain(survey.terrain, frame);
  DrawBuildings(survey.terrain, frame, &image);
  DrawFootprints(survey, frame, &image);
  DrawFlightLines(survey, frame, &image);
  DrawScaleBarAndCaption(survey, frame, &image);
  if (!cv::imwrite(path, image, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw Error("cannot write " + path);
  }
}

}  // namespace deepaat::sim
