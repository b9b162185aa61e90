#include "endoscan/marker/calibration_yaml.hpp"

#include "rotation_checks.hpp"

#include <endoscan/core/text_file.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>
#include <sstream>
#include <vector>

namespace endoscan::marker {
namespace {

using core::Status;

constexpr double kQuaternionNormTolerance = 1e-3;

const std::vector<std::string> kHandEyeKeys = {
    "T_ee_marker",          "T_camera_base", "samples", "residual_trans_mm_rms",
    "residual_rot_deg_rms", "method",        "created"};
const std::vector<std::string> kProbeTipKeys = {"T_marker_tip", "samples", "residual_mm_rms",
                                                "method", "created"};
const std::vector<std::string> kTransformKeys = {"translation_m", "rotation_xyzw"};

/// Prefixes messages with "<file>: <key>".
struct Where {
  std::string file;
  std::string at(const std::string& key) const { return file + ": " + key; }
};

std::string joined(const std::vector<std::string>& words) {
  std::string text;
  for (const std::string& word : words) text += (text.empty() ? "" : ", ") + word;
  return text;
}

Status load_map(const std::string& path, YAML::Node* root) {
  if (!std::filesystem::exists(path)) return Status::error(path + ": no such file");
  try {
    *root = YAML::LoadFile(path);
  } catch (const YAML::Exception& error) {
    return Status::error(path + ": not valid YAML: " + error.what());
  }
  if (!root->IsMap()) return Status::error(path + ": top level: not a map of keys");
  return Status::ok();
}

/// Every key present (in order of `keys`) and nothing else.
Status check_keys(const YAML::Node& map, const std::vector<std::string>& keys, const Where& where,
                  const std::string& prefix) {
  for (const auto& item : map) {
    const std::string& key = item.first.Scalar();
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      return Status::error(where.at(prefix + key) + ": unknown key (expected " + joined(keys) +
                           ")");
    }
  }
  for (const std::string& key : keys) {
    if (!map[key]) return Status::error(where.at(prefix + key) + ": missing");
  }
  return Status::ok();
}

Status read_number(const YAML::Node& node, const std::string& name, double* out) {
  if (!node.IsScalar()) return Status::error(name + ": not a number");
  try {
    *out = node.as<double>();
  } catch (const YAML::Exception&) {
    return Status::error(name + ": not a number (\"" + node.Scalar() + "\")");
  }
  if (!std::isfinite(*out)) return Status::error(name + ": not finite");
  return Status::ok();
}

Status read_vector(const YAML::Node& node, const std::string& name, std::size_t size,
                   std::vector<double>* out) {
  if (!node.IsSequence() || node.size() != size) {
    return Status::error(name + ": must be a list of " + std::to_string(size) + " numbers");
  }
  out->assign(size, 0.0);
  for (std::size_t i = 0; i < size; ++i) {
    const std::string item_name = name + "[" + std::to_string(i) + "]";
    if (Status s = read_number(node[i], item_name, &(*out)[i]); !s) return s;
  }
  return Status::ok();
}

Status read_rotation(const YAML::Node& node, const std::string& name, Eigen::Matrix3d* out) {
  std::vector<double> xyzw;
  if (Status s = read_vector(node, name, 4, &xyzw); !s) return s;
  const Eigen::Quaterniond q(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
  if (std::abs(q.norm() - 1.0) > kQuaternionNormTolerance) {
    return Status::error(name + ": not a unit quaternion (norm " + std::to_string(q.norm()) +
                         "); write [x, y, z, w] with x^2 + y^2 + z^2 + w^2 = 1");
  }
  *out = q.normalized().toRotationMatrix();
  return Status::ok();
}

Status read_transform(const YAML::Node& root, const std::string& key, const Where& where,
                      Eigen::Isometry3d* out) {
  const YAML::Node node = root[key];
  if (!node.IsMap()) {
    return Status::error(where.at(key) + ": must be a map {translation_m, rotation_xyzw}");
  }
  if (Status s = check_keys(node, kTransformKeys, where, key + "."); !s) return s;
  std::vector<double> t;
  if (Status s = read_vector(node["translation_m"], where.at(key + ".translation_m"), 3, &t); !s) {
    return s;
  }
  Eigen::Matrix3d rotation;
  if (Status s = read_rotation(node["rotation_xyzw"], where.at(key + ".rotation_xyzw"), &rotation);
      !s) {
    return s;
  }
  out->linear() = rotation;
  out->translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return Status::ok();
}

Status read_count(const YAML::Node& root, const std::string& key, const Where& where, int* out) {
  const YAML::Node node = root[key];
  if (!node.IsScalar()) return Status::error(where.at(key) + ": not an integer");
  try {
    *out = node.as<int>();
  } catch (const YAML::Exception&) {
    return Status::error(where.at(key) + ": not an integer");
  }
  if (*out < 0) return Status::error(where.at(key) + ": must be >= 0");
  return Status::ok();
}

Status read_residual(const YAML::Node& root, const std::string& key, const Where& where,
                     double* out) {
  if (Status s = read_number(root[key], where.at(key), out); !s) return s;
  if (*out < 0.0) return Status::error(where.at(key) + ": must be >= 0");
  return Status::ok();
}

Status read_text(const YAML::Node& root, const std::string& key, const Where& where,
                 std::string* out) {
  const YAML::Node node = root[key];
  if (node.IsNull()) {
    out->clear();
    return Status::ok();
  }
  if (!node.IsScalar()) return Status::error(where.at(key) + ": not a string");
  *out = node.Scalar();
  return Status::ok();
}

/// A YAML double-quoted scalar; control characters become \xNN escapes.
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char escape[8];
      std::snprintf(escape, sizeof(escape), "\\x%02x", static_cast<unsigned>(c));
      out += escape;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

void write_transform(std::ostream& out, const std::string& key, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(T.linear()));
  const Eigen::Vector3d& t = T.translation();
  out << key << ": {translation_m: [" << t.x() << ", " << t.y() << ", " << t.z()
      << "], rotation_xyzw: [" << q.x() << ", " << q.y() << ", " << q.z() << ", " << q.w()
      << "]}\n";
}

std::ostringstream precise_stream() {
  std::ostringstream out;
  out.precision(std::numeric_limits<double>::max_digits10);
  return out;
}

Status check_writable_pose(const std::string& path, const std::string& key,
                           const Eigen::Isometry3d& pose) {
  if (std::string p = detail::rigid_pose_problem(pose); !p.empty()) {
    return Status::error(path + ": " + key + " " + p + "; not written");
  }
  return Status::ok();
}

Status check_writable_value(const std::string& path, const std::string& key, double value) {
  if (std::isfinite(value) && value >= 0.0) return Status::ok();
  return Status::error(path + ": " + key + " must be finite and >= 0, got " +
                       std::to_string(value) + "; not written");
}

const char* const kTransformComment =
    "# Transforms follow ROS/tf: T_a_b maps coordinates in frame b into frame a.\n"
    "# translation_m in metres, rotation_xyzw a unit quaternion [x, y, z, w].\n";

Status check_hand_eye(const std::string& path, const HandEyeResult& r) {
  if (Status s = check_writable_pose(path, "T_ee_marker", r.T_ee_marker); !s) return s;
  if (Status s = check_writable_pose(path, "T_camera_base", r.T_camera_base); !s) return s;
  if (Status s = check_writable_value(path, "samples", r.samples); !s) return s;
  if (Status s = check_writable_value(path, "residual_trans_mm_rms", r.residual_trans_mm_rms); !s) {
    return s;
  }
  return check_writable_value(path, "residual_rot_deg_rms", r.residual_rot_deg_rms);
}

Status parse_hand_eye(const YAML::Node& root, const Where& where, HandEyeCalibration* out) {
  HandEyeResult& r = out->result;
  if (Status s = check_keys(root, kHandEyeKeys, where, ""); !s) return s;
  if (Status s = read_transform(root, "T_ee_marker", where, &r.T_ee_marker); !s) return s;
  if (Status s = read_transform(root, "T_camera_base", where, &r.T_camera_base); !s) return s;
  if (Status s = read_count(root, "samples", where, &r.samples); !s) return s;
  if (Status s = read_residual(root, "residual_trans_mm_rms", where, &r.residual_trans_mm_rms);
      !s) {
    return s;
  }
  if (Status s = read_residual(root, "residual_rot_deg_rms", where, &r.residual_rot_deg_rms); !s) {
    return s;
  }
  if (Status s = read_text(root, "method", where, &out->method); !s) return s;
  return read_text(root, "created", where, &out->created);
}

Status parse_probe_tip(const YAML::Node& root, const Where& where, ProbeTipCalibration* out) {
  if (Status s = check_keys(root, kProbeTipKeys, where, ""); !s) return s;
  if (Status s = read_transform(root, "T_marker_tip", where, &out->T_marker_tip); !s) return s;
  if (Status s = read_count(root, "samples", where, &out->samples); !s) return s;
  if (Status s = read_residual(root, "residual_mm_rms", where, &out->residual_mm_rms); !s) {
    return s;
  }
  if (Status s = read_text(root, "method", where, &out->method); !s) return s;
  return read_text(root, "created", where, &out->created);
}

}  // namespace

Status write_hand_eye_calibration(const std::string& path, const HandEyeCalibration& calibration) {
  const HandEyeResult& r = calibration.result;
  if (Status s = check_hand_eye(path, r); !s) return s;
  std::ostringstream out = precise_stream();
  out << "# endoscan hand-eye calibration (eye-to-hand: camera fixed, marker on the instrument).\n"
      << kTransformComment;
  out << "# T_ee_marker: marker M in the PSM end-effector frame E (PSM1).\n";
  write_transform(out, "T_ee_marker", r.T_ee_marker);
  out << "# T_camera_base: PSM1_base B in the left camera's optical frame C.\n";
  write_transform(out, "T_camera_base", r.T_camera_base);
  out << "# Poses used, and the RMS misfit of T_C^B * T_B^E_i * T_E^M against T_C^M_i.\n"
      << "samples: " << r.samples << "\n"
      << "residual_trans_mm_rms: " << r.residual_trans_mm_rms << "\n"
      << "residual_rot_deg_rms: " << r.residual_rot_deg_rms << "\n"
      << "method: " << quoted(calibration.method) << "\n"
      << "created: " << quoted(calibration.created) << "\n";
  return core::write_text_file(path, out.str());
}

Status read_hand_eye_calibration(const std::string& path, HandEyeCalibration* out) {
  if (out == nullptr) return Status::error(path + ": no output given (out is null)");
  YAML::Node root;
  if (Status s = load_map(path, &root); !s) return s;
  HandEyeCalibration calibration;
  if (Status s = parse_hand_eye(root, Where{path}, &calibration); !s) return s;
  *out = calibration;
  return Status::ok();
}

Status write_probe_tip_calibration(const std::string& path,
                                   const ProbeTipCalibration& calibration) {
  if (Status s = check_writable_pose(path, "T_marker_tip", calibration.T_marker_tip); !s) return s;
  if (Status s = check_writable_value(path, "samples", calibration.samples); !s) return s;
  if (Status s = check_writable_value(path, "residual_mm_rms", calibration.residual_mm_rms); !s) {
    return s;
  }
  std::ostringstream out = precise_stream();
  out << "# endoscan probe-tip calibration: probe tip D (looking along +z_D) in marker frame M.\n"
      << kTransformComment;
  write_transform(out, "T_marker_tip", calibration.T_marker_tip);
  out << "# Poses used, and the RMS distance (mm) of each pose's tip from the pivot point.\n"
      << "samples: " << calibration.samples << "\n"
      << "residual_mm_rms: " << calibration.residual_mm_rms << "\n"
      << "method: " << quoted(calibration.method) << "\n"
      << "created: " << quoted(calibration.created) << "\n";
  return core::write_text_file(path, out.str());
}

Status read_probe_tip_calibration(const std::string& path, ProbeTipCalibration* out) {
  if (out == nullptr) return Status::error(path + ": no output given (out is null)");
  YAML::Node root;
  if (Status s = load_map(path, &root); !s) return s;
  ProbeTipCalibration calibration;
  if (Status s = parse_probe_tip(root, Where{path}, &calibration); !s) return s;
  *out = calibration;
  return Status::ok();
}

std::string utc_timestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

}  // namespace endoscan::marker
