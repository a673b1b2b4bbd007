#include "mapper/sim/survey_writer.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "colmap_ext/database_writer.h"
#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "mapper/sim/descriptors.h"
#include "mapper/sim/flight_plan_plot.h"
#include "mapper/sim/ground_truth.h"
#include "mapper/sim/rendered_survey_writer.h"
#include "mapper/sim/simulation_options_io.h"

namespace deepaat::sim {
namespace fs = std::filesystem;
namespace {

// Buffered text output with a clear error on failure.
class TextFile {
 public:
  explicit TextFile(const std::string& path) : path_(path), file_(std::fopen(path.c_str(), "wb")) {
    if (file_ == nullptr) throw Error("cannot create " + path);
  }
  ~TextFile() {
    if (file_ != nullptr) std::fclose(file_);
  }
  void Write(const char* data, size_t size) {
    if (std::fwrite(data, 1, size, file_) != size) throw Error("cannot write " + path_);
  }
  void Close() {
    const int status = std::fclose(file_);
    file_ = nullptr;
    if (status != 0) throw Error("cannot write " + path_);
  }

 private:
  std::string path_;
  FILE* file_;
};

// Items [0, n) in batches: prepare(batch size), then compute(item, slot)
// on num_threads threads, then write(item, slot) in order on this thread;
// progress(items done) every 16 batches and at the end.
template <typename Prepare, typename Compute, typename Write, typename Progress>
void InParallelBatches(size_t n, int num_threads, Prepare prepare, Compute compute, Write write,
                       Progress progress) {
  const size_t batch = 64;
  prepare(batch);
  for (size_t begin = 0; begin < n; begin += batch) {
    const size_t end = std::min(n, begin + batch);
    std::vector<std::thread> threads;
    for (int thread = 0; thread < num_threads; ++thread) {
      threads.emplace_back([&, thread]() {
        for (size_t i = begin + thread; i < end; i += num_threads) compute(i, i - begin);
      });
    }
    for (std::thread& thread : threads) thread.join();
    for (size_t i = begin; i < end; ++i) write(i, i - begin);
    if (end == n || (end / batch) % 16 == 0) progress(end);
  }
}

void WriteDatabase(const SimulatedSurvey& survey, const std::string& path, bool verbose) {
  DatabaseWriter writer(path);
  Camera camera = survey.prior_camera;
  camera.camera_id = 1;
  writer.WriteCamera(camera);
  for (const SimulatedImage& image : survey.images) {
    DatabaseImage row;
    row.image_id = image.image_id;
    row.name = image.name;
    row.camera_id = 1;
    PositionPrior prior;
    prior.position = survey.enu_frame.EnuToWgs84(image.gps_enu);
    prior.coordinate_system = PriorCoordinateSystem::kWGS84;
    row.position_prior = prior;
    writer.WriteImage(row);
  }
  // Rows are computed in parallel batches and written in order (SQLite
  // takes one writer).
  const int num_threads = std::max(1, survey.options.num_threads);
  std::vector<FeatureKeypoints> keypoints;
  std::vector<FeatureDescriptors> descriptors;
  InParallelBatches(
      survey.images.size(), num_threads,
      [&](size_t batch_size) {
        keypoints.resize(batch_size);
        descriptors.resize(batch_size);
      },
      [&](size_t i, size_t slot) {
        keypoints[slot] = SurveyKeypoints(survey, i);
        descriptors[slot] = SurveyDescriptors(survey, i);
      },
      [&](size_t i, size_t slot) {
        writer.WriteKeypoints(survey.images[i].image_id, keypoints[slot]);
        writer.WriteDescriptors(survey.images[i].image_id, descriptors[slot]);
      },
      [&](size_t done) {
        if (verbose) {
          LOG(INFO) << "simulate: wrote features of " << done << "/" << survey.images.size()
                    << " images";
        }
      });
  std::vector<TwoViewGeometry> geometries;
  InParallelBatches(
      survey.pairs.size(), num_threads, [&](size_t batch_size) { geometries.resize(batch_size); },
      [&](size_t p, size_t slot) {
        geometries[slot] = SurveyTwoViewGeometry(survey, survey.pairs[p]);
      },
      [&](size_t p, size_t slot) {
        const SimulatedPair& pair = survey.pairs[p];
        writer.WriteMatches(survey.images[pair.image_index1].image_id,
                            survey.images[pair.image_index2].image_id, PutativeMatches(pair));
        writer.WriteTwoViewGeometry(geometries[slot]);
      },
      [&](size_t done) {
        if (verbose) {
          LOG(INFO) << "simulate: wrote matches of " << done << "/" << survey.pairs.size()
                    << " pairs";
        }
      });
  writer.Commit();
}

void WriteLabels(const SimulatedSurvey& survey, const std::string& path) {
  TextFile file(path);
  std::string buffer;
  char line[64];
  for (const SimulatedImage& image : survey.images) {
    for (size_t k = 0; k < image.labels.size(); ++k) {
      if (image.labels[k] == KeypointLabel::kUnmatched) continue;
      const int n = std::snprintf(line, sizeof(line), "%u %zu %d\n", image.image_id, k,
                                  image.labels[k] == KeypointLabel::kInlier ? 1 : 0);
      buffer.append(line, n);
    }
    if (buffer.size() > (1u << 20)) {
      file.Write(buffer.data(), buffer.size());
      buffer.clear();
    }
  }
  file.Write(buffer.data(), buffer.size());
  file.Close();
}

void WriteGps(const SimulatedSurvey& survey, const std::string& path) {
  TextFile file(path);
  char line[256];
  for (const SimulatedImage& image : survey.images) {
    const Eigen::Vector3d c = image.pose.Center();
    const Eigen::Vector3d& g = image.gps_enu;
    const int n = std::snprintf(line, sizeof(line), "%s %.4f %.4f %.4f %.4f %.4f %.4f\n",
                                image.name.c_str(), c.x(), c.y(), c.z(), g.x(), g.y(), g.z());
    file.Write(line, n);
  }
  file.Close();
}

// The truth of the GPS outliers: one line per moved image.
void WriteGpsOutliers(const SimulatedSurvey& survey, const std::string& path) {
  TextFile file(path);
  char line[256];
  for (const SimulatedImage& image : survey.images) {
    if (image.gps_outlier.kind == GpsOutlierKind::kNone) continue;
    const Eigen::Vector3d& d = image.gps_outlier.offset;
    const int n = std::snprintf(line, sizeof(line), "%s %s %.4f %.4f %.4f\n", image.name.c_str(),
                                GpsOutlierKindName(image.gps_outlier.kind), d.x(), d.y(), d.z());
    file.Write(line, n);
  }
  file.Close();
}

}  // namespace

void WriteSurvey(const SimulatedSurvey& survey, const std::string& dir,
                 const WriteSurveyOptions& options) {
  fs::path target = fs::absolute(fs::path(dir).lexically_normal());
  if (!target.has_filename()) target = target.parent_path();  // "out/"
  std::error_code ec;
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target) || !fs::is_empty(target)) {
      throw Error("output path " + dir + " already exists and is not an empty folder");
    }
  }
  if (!target.has_parent_path() || !fs::is_directory(target.parent_path(), ec)) {
    throw Error("output path " + dir + ": parent folder does not exist");
  }
  const fs::path temp = target.parent_path() /
                        ("." + target.filename().string() + ".partial-" + std::to_string(getpid()));
  fs::remove_all(temp, ec);
  fs::create_directories(temp / "reference");
  const bool verbose = survey.options.verbose;
  try {
    if (survey.options.render.images) {
      // Photos instead of a database: COLMAP makes the database, `deepaat label` the labels.
      WriteRenderedSurvey(survey, temp.string());
    } else {
      WriteDatabase(survey, (temp / "database.db").string(), verbose);
      const SparseModel reference = BuildReferenceModel(survey);
      WriteModel(reference, (temp / "reference").string(), ModelFormat::kBinary);
      survey.enu_frame.Write((temp / "reference" / "origin.txt").string());
      if (verbose) {
        LOG(INFO) << "simulate: reference model: " << reference.points3D.size() << " points, "
                  << reference.NumObservations() << " observations, mean track length "
                  << reference.MeanTrackLength();
      }
      WriteLabels(survey, (temp / "labels.txt").string());
    }
    WriteGps(survey, (temp / "gps.txt").string());
    WriteGpsOutliers(survey, (temp / "gps_outliers.txt").string());
    if (options.write_plot) WriteFlightPlanImage(survey, (temp / "flight_plan.png").string());
    if (options.write_options && !survey.options.render.images) {
      std::ofstream file(temp / "simulation.json");
      file << SimulationOptionsToJson(survey.options);
      if (!file) throw Error("cannot write " + (target / "simulation.json").string());
    }
    if (fs::exists(target)) fs::remove(target);  // the empty folder
    fs::rename(temp, target);
  } catch (...) {
    fs::remove_all(temp, ec);
    throw;
  }
  LOG_IF(INFO, verbose) << "simulate: wrote " << target.string();
}

}  // namespace deepaat::sim
