#include "mapper/sim/rendered_survey_writer.h"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/timer.h"
#include "mapper/sim/drone_exif.h"
#include "mapper/sim/renderer.h"
#include "mapper/sim/simulation_options_io.h"

namespace deepaat::sim {
namespace fs = std::filesystem;
namespace {

// Capture time as EXIF writes it: a fixed morning plus the plan's time.
std::string ExifDateTime(double time_s) {
  const long seconds = 9 * 3600 + static_cast<long>(time_s);
  char text[32];
  std::snprintf(text, sizeof(text), "2024:06:01 %02ld:%02ld:%02ld", (seconds / 3600) % 24,
                (seconds / 60) % 60, seconds % 60);
  return text;
}

DroneExif MakeExif(const SimulatedSurvey& survey, const SimulatedImage& image) {
  const RenderOptions& render = survey.options.render;
  const Camera& camera = survey.camera;
  DroneExif exif;
  exif.make = render.make;
  exif.model = render.model;
  exif.width = static_cast<int>(camera.width);
  exif.height = static_cast<int>(camera.height);
  exif.focal_length_mm = camera.params[0] * render.sensor_width_mm / camera.width;
  exif.focal_length_35mm = FocalLength35mm(camera.params[0], exif.width, exif.height);
  const Eigen::Vector3d wgs84 = survey.enu_frame.EnuToWgs84(image.gps_enu);
  exif.latitude_deg = wgs84.x();
  exif.longitude_deg = wgs84.y();
  exif.altitude_m = wgs84.z();
  exif.date_time = ExifDateTime(image.plan.time_s);
  return exif;
}

void WriteImage(const SimulatedSurvey& survey, const SurveyRenderer& renderer, size_t i,
                const fs::path& dir) {
  const SimulatedImage& image = survey.images[i];
  const RenderedImage rendered = renderer.Render(i);
  const std::string path = (dir / "images" / image.name).string();
  if (!cv::imwrite(path, rendered.bgr,
                   {cv::IMWRITE_JPEG_QUALITY, survey.options.render.jpeg_quality})) {
    throw Error("cannot write " + path);
  }
  WriteDroneExif(path, MakeExif(survey, image));
  if (survey.options.render.write_depth) {
    const std::string depth_path =
        (dir / "depth" / (fs::path(image.name).stem().string() + ".tiff")).string();
    if (!cv::imwrite(depth_path, rendered.depth)) throw Error("cannot write " + depth_path);
  }
}

}  // namespace

SparseModel BuildPhotoReferenceModel(const SimulatedSurvey& survey) {
  SparseModel model;
  model.cameras.push_back(survey.camera);
  model.cameras.back().camera_id = 1;
  for (const SimulatedImage& image : survey.images) {
    ModelImage model_image;
    model_image.image_id = image.image_id;
    model_image.camera_id = 1;
    model_image.name = image.name;
    model_image.SetPose(image.pose.R, image.pose.t);
    model.images.push_back(model_image);
  }
  return model;
}

void WriteRenderedSurvey(const SimulatedSurvey& survey, const std::string& dir_string) {
  const fs::path dir(dir_string);
  fs::create_directories(dir / "images");
  fs::create_directories(dir / "reference");
  if (survey.options.render.write_depth) fs::create_directories(dir / "depth");
  WriteModel(BuildPhotoReferenceModel(survey), (dir / "reference").string(), ModelFormat::kBinary);
  survey.enu_frame.Write((dir / "reference" / "origin.txt").string());
  {
    std::ofstream file(dir / "exif_gps.txt");
    for (const SimulatedImage& image : survey.images) {
      const DroneExif exif = MakeExif(survey, image);
      char line[160];
      std::snprintf(line, sizeof(line), "%s %.10f %.10f %.3f\n", image.name.c_str(),
                    exif.latitude_deg, exif.longitude_deg, exif.altitude_m);
      file << line;
    }
    if (!file) throw Error("cannot write " + (dir / "exif_gps.txt").string());
  }
  {
    std::ofstream file(dir / "simulation.json");
    file << SimulationOptionsToJson(survey.options);
    if (!file) throw Error("cannot write " + (dir / "simulation.json").string());
  }

  const Timer timer;
  const SurveyRenderer renderer(survey);
  const size_t n = survey.images.size();
  std::atomic<size_t> next{0}, done{0};
  std::exception_ptr failure;
  std::mutex mutex;
  const auto work = [&]() {
    for (size_t i = next++; i < n; i = next++) {
      try {
        WriteImage(survey, renderer, i, dir);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = n;
        return;
      }
      const size_t count = ++done;
      if (survey.options.verbose && (count % 20 == 0 || count == n)) {
        const std::lock_guard<std::mutex> lock(mutex);
        const double seconds = timer.ElapsedSeconds();
        char line[128];
        std::snprintf(line, sizeof(line),
                      "simulate: rendered %zu/%zu images (%.2f s per image per thread)", count, n,
                      seconds * std::max(1, survey.options.num_threads) / count);
        LOG(INFO) << line;
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < std::max(1, survey.options.num_threads); ++t) threads.emplace_back(work);
  work();
  for (std::thread& thread : threads) thread.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace deepaat::sim
