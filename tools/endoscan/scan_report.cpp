#include "scan_report.hpp"

#include "endoscan/scan/checks.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace endoscan::cli {
namespace {

constexpr double kMmPerM = 1e3;
constexpr double kNsPerS = 1e9;
constexpr int kPlotPx = 800;

struct Moments {
  double sum = 0.0;
  double sum_sq = 0.0;
  double max = 0.0;
  int n = 0;
  void add(double v) {
    sum += v;
    sum_sq += v * v;
    max = std::max(max, v);
    ++n;
  }
  double mean() const { return n > 0 ? sum / n : 0.0; }
  double std() const { return n > 1 ? std::sqrt(std::max(0.0, sum_sq / n - mean() * mean())) : 0.0; }
};

/// The filtered pose nearest in time to `stamp_ns`, if one is within 20 ms.
const StampedTip* nearest(const std::vector<StampedTip>& tips, std::int64_t stamp_ns) {
  const auto it = std::lower_bound(tips.begin(), tips.end(), stamp_ns,
                                   [](const StampedTip& t, std::int64_t s) { return t.stamp_ns < s; });
  const StampedTip* best = nullptr;
  for (auto c = it == tips.begin() ? it : it - 1; c != tips.end() && c <= it; ++c) {
    if (best == nullptr || std::llabs(c->stamp_ns - stamp_ns) < std::llabs(best->stamp_ns - stamp_ns)) best = &*c;
  }
  return best != nullptr && std::llabs(best->stamp_ns - stamp_ns) < 20'000'000 ? best : nullptr;
}

bool write_planned(const ScanRecord& record, const std::string& path) {
  std::ofstream out(path);
  out << "part,index,x_m,y_m,z_m,qx,qy,qz,qw\n";
  auto rows = [&out](const char* part, const std::vector<Eigen::Isometry3d>& poses) {
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const Eigen::Vector3d t = poses[i].translation();
      const Eigen::Quaterniond q(poses[i].rotation());
      out << part << ',' << i << ',' << t.x() << ',' << t.y() << ',' << t.z() << ',' << q.x() << ',' << q.y() << ','
          << q.z() << ',' << q.w() << '\n';
    }
  };
  rows("global", record.planned_global);
  rows("local", record.planned_local);
  return static_cast<bool>(out);
}

bool write_tips(const ScanRecord& record, const std::string& path) {
  std::ofstream out(path);
  out << "source,t_s,x_m,y_m,z_m\n";
  const std::int64_t t0 = record.truth.empty() ? (record.filtered.empty() ? 0 : record.filtered.front().stamp_ns)
                                               : record.truth.front().stamp_ns;
  auto rows = [&out, t0](const char* source, const std::vector<StampedTip>& tips) {
    for (const StampedTip& tip : tips) {
      const Eigen::Vector3d t = tip.pose.translation();
      out << source << ',' << static_cast<double>(tip.stamp_ns - t0) / kNsPerS << ',' << t.x() << ',' << t.y() << ','
          << t.z() << '\n';
    }
  };
  rows("true", record.truth);
  rows("filtered", record.filtered);
  return static_cast<bool>(out);
}

/// Planned (grey), filtered (blue) and true (red) tip positions on the start pose's tangent plane.
bool write_plot(const ScanRecord& record, const std::string& path) {
  if (record.planned_local.empty()) return true;
  const Eigen::Isometry3d to_plane = record.planned_local.front().inverse();
  double half_mm = 0.1;
  for (const auto& p : record.planned_local) half_mm = std::max(half_mm, kMmPerM * (to_plane * p.translation()).head<2>().cwiseAbs().maxCoeff());
  const double px_per_mm = 0.45 * kPlotPx / half_mm;
  auto pixel = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d xy = kMmPerM * (to_plane * p).head<2>();
    const double centre_px = 0.5 * kPlotPx;
    return cv::Point(static_cast<int>(centre_px + xy.x() * px_per_mm), static_cast<int>(centre_px + xy.y() * px_per_mm));
  };
  cv::Mat plot(kPlotPx, kPlotPx, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 1; i < record.planned_local.size(); ++i) {
    cv::line(plot, pixel(record.planned_local[i - 1].translation()), pixel(record.planned_local[i].translation()),
             cv::Scalar(170, 170, 170), 3, cv::LINE_AA);
  }
  auto trace = [&](const std::vector<StampedTip>& tips, const cv::Scalar& colour) {
    const std::int64_t from = record.local_path.empty() ? 0 : record.local_path.start_ns();
    const std::int64_t to = record.local_path.empty() ? 0 : record.local_path.end_ns();
    for (std::size_t i = 1; i < tips.size(); ++i) {
      if (tips[i].stamp_ns < from || tips[i].stamp_ns > to) continue;
      cv::line(plot, pixel(tips[i - 1].pose.translation()), pixel(tips[i].pose.translation()), colour, 1, cv::LINE_AA);
    }
  };
  trace(record.filtered, cv::Scalar(200, 80, 0));
  trace(record.truth, cv::Scalar(0, 0, 220));
  cv::putText(plot, record.region_id + ": planned (grey), filtered (blue), true (red); " +
                        scan::detail::fixed(2.0 * half_mm / 0.9, 2) + " mm across",
              cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return cv::imwrite(path, plot);
}

bool write_accuracy(const ScanRecord& record, const ScanAccuracy& a, const std::string& path) {
  std::ofstream out(path);
  out << "region: " << record.region_id << "\nfinal_state: " << record.final_state << "\nmessage: \""
      << record.final_message << "\"\nduration_s: " << record.duration_s
      << "\ncoverage_percent: " << 100.0 * record.coverage_fraction << "\nlocal_samples: " << a.samples
      << "\n# true tip against the desired pose of the timed local path, at the truth's stamps\n"
      << "in_plane_mm: {mean: " << a.in_plane_mm_mean << ", std: " << a.in_plane_mm_std << ", max: " << a.in_plane_mm_max
      << "}\nnormal_mm_mean: " << a.normal_mm_mean << "  # the depth servo's offset from the reconstructed surface"
      << "\nrotation_deg: {mean: " << a.rot_deg_mean << ", std: " << a.rot_deg_std
      << "}\nfilter_error_mm_mean: " << a.filter_mm_mean << "\n";
  return static_cast<bool>(out);
}

}  // namespace

ScanAccuracy compute_scan_accuracy(const ScanRecord& record) {
  ScanAccuracy a;
  if (record.local_path.empty()) return a;
  Moments in_plane;
  Moments normal;
  Moments rot;
  Moments filter;
  for (const StampedTip& truth : record.truth) {
    if (truth.stamp_ns < record.local_path.start_ns() || truth.stamp_ns > record.local_path.end_ns()) continue;
    const Eigen::Isometry3d desired = record.local_path.sample(truth.stamp_ns).pose;
    const Eigen::Vector3d e = desired.linear().transpose() * (truth.pose.translation() - desired.translation());
    in_plane.add(kMmPerM * e.head<2>().norm());
    normal.add(kMmPerM * e.z());
    rot.add(scan::detail::rotation_angle_deg(desired.linear().transpose() * truth.pose.linear()));
    if (const StampedTip* f = nearest(record.filtered, truth.stamp_ns)) {
      filter.add(kMmPerM * (f->pose.translation() - truth.pose.translation()).norm());
    }
  }
  a.samples = in_plane.n;
  a.in_plane_mm_mean = in_plane.mean();
  a.in_plane_mm_std = in_plane.std();
  a.in_plane_mm_max = in_plane.max;
  a.normal_mm_mean = normal.mean();
  a.rot_deg_mean = rot.mean();
  a.rot_deg_std = rot.std();
  a.filter_mm_mean = filter.mean();
  return a;
}

core::Status write_scan_report(const ScanRecord& record, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return core::Status::error("cannot create " + dir + ": " + ec.message());
  const std::string base = dir + "/" + record.region_id;
  if (!write_planned(record, base + "_planned.csv")) return core::Status::error("cannot write " + base + "_planned.csv");
  if (!write_tips(record, base + "_tip.csv")) return core::Status::error("cannot write " + base + "_tip.csv");
  if (!write_plot(record, base + "_trajectory.png")) return core::Status::error("cannot write " + base + "_trajectory.png");
  if (!write_accuracy(record, compute_scan_accuracy(record), base + "_accuracy.yaml")) {
    return core::Status::error("cannot write " + base + "_accuracy.yaml");
  }
  return core::Status::ok();
}

}  // namespace endoscan::cli
