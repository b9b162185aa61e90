#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <endoscan/core/text_file.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

namespace endoscan::stereo {
namespace {

using core::Status;

/// Where a key sits, for messages: "<file>: <section.>key".
struct Where {
  std::string file;
  std::string prefix;  ///< "" or "left." etc.
  std::string at(const std::string& key) const { return file + ": " + prefix + key; }
};

Status read_scalar_int(const YAML::Node& parent, const std::string& key, const Where& where,
                       int* out) {
  const YAML::Node node = parent[key];
  if (!node) return Status::error(where.at(key) + ": missing");
  try {
    *out = node.as<int>();
  } catch (const YAML::Exception&) {
    return Status::error(where.at(key) + ": not an integer");
  }
  return Status::ok();
}

Status read_numbers(const YAML::Node& node, const std::string& name, std::vector<double>* out) {
  if (!node || !node.IsSequence()) return Status::error(name + ": missing or not a list");
  out->clear();
  for (const auto& item : node) {
    double value = 0.0;
    try {
      value = item.as<double>();
    } catch (const YAML::Exception&) {
      return Status::error(name + ": not a number");
    }
    if (!std::isfinite(value)) return Status::error(name + ": not finite");
    out->push_back(value);
  }
  return Status::ok();
}

/// A {rows, cols, data} matrix; rows/cols < 0 accept any size (data must still match them).
Status read_matrix(const YAML::Node& parent, const std::string& key, int rows, int cols,
                   const Where& where, std::vector<double>* data) {
  const YAML::Node node = parent[key];
  if (!node || !node.IsMap()) return Status::error(where.at(key) + ": missing or not a map");
  const Where inner{where.file, where.prefix + key + "."};
  int file_rows = 0;
  int file_cols = 0;
  if (Status s = read_scalar_int(node, "rows", inner, &file_rows); !s) return s;
  if (Status s = read_scalar_int(node, "cols", inner, &file_cols); !s) return s;
  if ((rows >= 0 && file_rows != rows) || (cols >= 0 && file_cols != cols)) {
    return Status::error(where.at(key) + ": is " + std::to_string(file_rows) + "x" +
                         std::to_string(file_cols) + ", expected " + std::to_string(rows) + "x" +
                         (cols >= 0 ? std::to_string(cols) : std::string("N")));
  }
  if (Status s = read_numbers(node["data"], inner.at("data"), data); !s) return s;
  if (data->size() != static_cast<std::size_t>(file_rows) * static_cast<std::size_t>(file_cols)) {
    return Status::error(inner.at("data") + ": has " + std::to_string(data->size()) +
                         " numbers, rows x cols is " + std::to_string(file_rows * file_cols));
  }
  return Status::ok();
}

template <int R, int C>
Status read_matx(const YAML::Node& parent, const std::string& key, const Where& where,
                 cv::Matx<double, R, C>* out) {
  std::vector<double> data;
  if (Status s = read_matrix(parent, key, R, C, where, &data); !s) return s;
  for (int i = 0; i < R * C; ++i) out->val[i] = data[static_cast<std::size_t>(i)];
  return Status::ok();
}

Status read_string(const YAML::Node& parent, const std::string& key, const Where& where,
                   std::string* out) {
  const YAML::Node node = parent[key];
  if (!node) return Status::error(where.at(key) + ": missing");
  if (node.IsNull()) {
    out->clear();
    return Status::ok();
  }
  if (!node.IsScalar()) return Status::error(where.at(key) + ": not a string");
  *out = node.as<std::string>();
  return Status::ok();
}

Status read_size(const YAML::Node& root, const Where& where, CameraCalibration* out) {
  if (Status s = read_scalar_int(root, "image_width", where, &out->width_px); !s) return s;
  if (Status s = read_scalar_int(root, "image_height", where, &out->height_px); !s) return s;
  if (out->width_px <= 0) return Status::error(where.at("image_width") + ": must be positive");
  if (out->height_px <= 0) return Status::error(where.at("image_height") + ": must be positive");
  return Status::ok();
}

Status parse_camera(const YAML::Node& root, const Where& where, CameraCalibration* out) {
  if (!root || !root.IsMap()) {
    const std::string section = where.prefix.empty()
                                    ? std::string("top level")
                                    : where.prefix.substr(0, where.prefix.size() - 1);
    return Status::error(where.file + ": " + section + ": missing or not a map");
  }
  CameraCalibration cam;
  if (Status s = read_size(root, where, &cam); !s) return s;
  if (Status s = read_string(root, "camera_name", where, &cam.camera_name); !s) return s;
  if (Status s = read_matx(root, "camera_matrix", where, &cam.K); !s) return s;
  if (Status s = read_string(root, "distortion_model", where, &cam.distortion_model); !s) return s;
  if (Status s = read_matrix(root, "distortion_coefficients", 1, -1, where, &cam.D); !s) return s;
  if (Status s = read_matx(root, "rectification_matrix", where, &cam.R); !s) return s;
  if (Status s = read_matx(root, "projection_matrix", where, &cam.P); !s) return s;
  *out = cam;
  return Status::ok();
}

Status load_yaml(const std::string& path, YAML::Node* root) {
  if (!std::filesystem::exists(path)) return Status::error(path + ": no such file");
  try {
    *root = YAML::LoadFile(path);
  } catch (const YAML::Exception& error) {
    return Status::error(path + ": not valid YAML: " + error.what());
  }
  return Status::ok();
}

bool plain_yaml_word(const std::string& text) {
  if (text.empty()) return false;
  for (const char c : text) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' ||
                    c == '.' || c == '/';
    if (!ok) return false;
  }
  return true;
}

std::string quoted(const std::string& text) {
  if (plain_yaml_word(text)) return text;
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

void write_matrix(std::ostream& out, const std::string& indent, const std::string& key, int rows,
                  int cols, const double* data) {
  out << indent << key << ":\n"
      << indent << "  rows: " << rows << "\n"
      << indent << "  cols: " << cols << "\n"
      << indent << "  data: [";
  for (int i = 0; i < rows * cols; ++i) out << (i > 0 ? ", " : "") << data[i];
  out << "]\n";
}

void write_camera(std::ostream& out, const std::string& indent, const CameraCalibration& cam) {
  out << indent << "image_width: " << cam.width_px << "\n"
      << indent << "image_height: " << cam.height_px << "\n"
      << indent << "camera_name: " << quoted(cam.camera_name) << "\n";
  write_matrix(out, indent, "camera_matrix", 3, 3, cam.K.val);
  out << indent << "distortion_model: " << quoted(cam.distortion_model) << "\n";
  write_matrix(out, indent, "distortion_coefficients", 1, static_cast<int>(cam.D.size()),
               cam.D.data());
  write_matrix(out, indent, "rectification_matrix", 3, 3, cam.R.val);
  write_matrix(out, indent, "projection_matrix", 3, 4, cam.P.val);
}

std::ostringstream precise_stream() {
  std::ostringstream out;
  out.precision(std::numeric_limits<double>::max_digits10);
  return out;
}

Status parse_stereo_section(const YAML::Node& root, const Where& where, StereoCalibration* out) {
  const YAML::Node stereo = root["stereo"];
  if (!stereo || !stereo.IsMap()) return Status::error(where.at("stereo") + ": missing or not a map");
  const Where inner{where.file, "stereo."};
  if (Status s = read_matx(stereo, "rotation", inner, &out->R_right_left); !s) return s;
  std::vector<double> t;
  if (Status s = read_numbers(stereo["translation_m"], inner.at("translation_m"), &t); !s) return s;
  if (t.size() != 3) return Status::error(inner.at("translation_m") + ": needs 3 numbers");
  out->T_right_left_m = cv::Vec3d(t[0], t[1], t[2]);
  out->rms_px = 0.0;
  if (const YAML::Node rms = stereo["rms_px"]; rms) {
    try {
      out->rms_px = rms.as<double>();
    } catch (const YAML::Exception&) {
      return Status::error(inner.at("rms_px") + ": not a number");
    }
  }
  return Status::ok();
}

std::string sibling_file(const std::string& stereo_path, const std::string& suffix) {
  const std::filesystem::path path(stereo_path);
  const std::string extension = path.has_extension() ? path.extension().string() : ".yaml";
  return (path.parent_path() / (path.stem().string() + suffix + extension)).string();
}

}  // namespace

CameraInfoArrays to_camera_info_arrays(const CameraCalibration& calibration) {
  CameraInfoArrays info;
  info.width_px = calibration.width_px;
  info.height_px = calibration.height_px;
  info.distortion_model = calibration.distortion_model;
  info.d = calibration.D;
  std::copy(calibration.K.val, calibration.K.val + 9, info.k.begin());
  std::copy(calibration.R.val, calibration.R.val + 9, info.r.begin());
  std::copy(calibration.P.val, calibration.P.val + 12, info.p.begin());
  return info;
}

CameraCalibration from_camera_info_arrays(const CameraInfoArrays& info,
                                          const std::string& camera_name) {
  CameraCalibration calibration;
  calibration.camera_name = camera_name;
  calibration.width_px = info.width_px;
  calibration.height_px = info.height_px;
  calibration.distortion_model = info.distortion_model;
  calibration.D = info.d;
  std::copy(info.k.begin(), info.k.end(), calibration.K.val);
  std::copy(info.r.begin(), info.r.end(), calibration.R.val);
  std::copy(info.p.begin(), info.p.end(), calibration.P.val);
  return calibration;
}

Status read_camera_calibration(const std::string& path, CameraCalibration* out) {
  YAML::Node root;
  if (Status s = load_yaml(path, &root); !s) return s;
  return parse_camera(root, Where{path, ""}, out);
}

Status write_camera_calibration(const std::string& path, const CameraCalibration& calibration) {
  std::ostringstream out = precise_stream();
  write_camera(out, "", calibration);
  return core::write_text_file(path, out.str());
}

Status read_stereo_calibration(const std::string& path, StereoCalibration* out) {
  YAML::Node root;
  if (Status s = load_yaml(path, &root); !s) return s;
  if (!root.IsMap()) return Status::error(path + ": top level: not a map");
  StereoCalibration stereo;
  if (Status s = parse_camera(root["left"], Where{path, "left."}, &stereo.left); !s) return s;
  if (Status s = parse_camera(root["right"], Where{path, "right."}, &stereo.right); !s) return s;
  if (Status s = parse_stereo_section(root, Where{path, ""}, &stereo); !s) return s;
  *out = stereo;
  return Status::ok();
}

Status write_stereo_calibration(const std::string& path, const StereoCalibration& calibration) {
  std::ostringstream out = precise_stream();
  out << "# Stereo calibration (endoscan calibrate stereo). left/right: camera_calibration_parsers\n"
      << "# format; stereo: x_right = rotation * x_left + translation_m (cv::stereoCalibrate).\n";
  out << "left:\n";
  write_camera(out, "  ", calibration.left);
  out << "right:\n";
  write_camera(out, "  ", calibration.right);
  out << "stereo:\n";
  write_matrix(out, "  ", "rotation", 3, 3, calibration.R_right_left.val);
  const cv::Vec3d& t = calibration.T_right_left_m;
  out << "  translation_m: [" << t[0] << ", " << t[1] << ", " << t[2] << "]\n"
      << "  rms_px: " << calibration.rms_px << "\n";
  if (Status s = core::write_text_file(path, out.str()); !s) return s;
  if (Status s = write_camera_calibration(left_camera_file(path), calibration.left); !s) return s;
  return write_camera_calibration(right_camera_file(path), calibration.right);
}

std::string left_camera_file(const std::string& stereo_path) {
  return sibling_file(stereo_path, "_left");
}

std::string right_camera_file(const std::string& stereo_path) {
  return sibling_file(stereo_path, "_right");
}

}  // namespace endoscan::stereo
