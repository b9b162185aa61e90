#pragma once
/// @file instrument.hpp
/// The probe instrument as the laparoscope sees it: the da Vinci tool's shaft, the pCLE
/// probe it holds, and the adapter plate carrying the dot marker.
///
/// Geometry in the probe-tip frame D (see geometry.hpp): the tip is D's origin and the probe
/// looks along +z_D, so everything else lies at z_D < 0. With the defaults:
/// - the probe, a 2.6 mm cylinder on the z_D axis from the tip back to z_D = -30 mm;
/// - the adapter plate, 10 x 8 x 2.5 mm (the marker's plate size), its printed face 3.5 mm
///   from the probe axis on the -y_D side, its centre 20 mm back from the tip;
/// - the tool shaft, an 8 mm cylinder from the wrist point W on the probe axis at
///   z_D = -26 mm, 150 mm long, coaxial with the probe unless the wrist is pitched
///   (shaft_pitch_rad swings its far end toward -y_D, in front of the marker face, as when
///   the jaws hold the probe at an angle).
///
/// Marker frame M relative to D (marker_tilt_rad = 0): x_M = -x_D, y_M = -z_D (up the probe),
/// z_M = -y_D (the printed face looks along -y_D); origin at (0, -standoff, -back) in D, so
/// the tip is at (0, -back, -standoff) in M: 20 mm "below" the marker centre in the drawing
/// and 3.5 mm behind its face. Seen from a camera with the probe upright in the image
/// (z_D pointing down the image, y_D into the scene) the marker faces the camera, upright.
/// A positive tilt turns the face about x_M toward -z_D (back up the probe, toward a camera
/// looking down the instrument).

#include "endoscan/sim/geometry.hpp"
#include "endoscan/sim/marker.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace endoscan::sim {

enum class InstrumentMaterial : std::uint8_t {
  kShaft,       ///< dark anodised metal, glossy
  kProbe,       ///< grey probe sheath with a steel sheen
  kAdapter,     ///< white 3D-printed plastic
  kMarkerFace,  ///< the printed face: black dots on white (Marker::ink)
};

/// A triangle mesh in frame D: per-vertex normals (smooth on cylinders, flat on boxes),
/// triangles counter-clockwise seen from outside, a material per triangle. Closed surfaces,
/// so back faces may be culled.
struct InstrumentMesh {
  struct Triangle {
    std::array<int, 3> v{};
    InstrumentMaterial material = InstrumentMaterial::kShaft;
  };
  std::vector<Vec3> vertices;
  std::vector<Vec3> normals;
  std::vector<Triangle> triangles;
};

/// Dimensions of the instrument (metres, radians). Defaults as listed in the file comment:
/// a Cellvizio-like 2.6 mm probe held by an 8 mm da Vinci tool through a 3D-printed adapter.
struct InstrumentConfig {
  double probe_diameter_m = 0.0026;
  double probe_length_m = 0.030;      ///< tip to where the probe disappears into the tool
  double shaft_diameter_m = 0.008;
  double shaft_start_m = 0.026;       ///< tip to the wrist point W (the shaft's front end)
  double shaft_length_m = 0.150;
  double shaft_pitch_rad = 0.0;       ///< wrist angle between shaft and probe; |.| <= pi/3
  double marker_back_m = 0.020;       ///< tip to the marker centre, along -z_D
  double marker_standoff_m = 0.0035;  ///< probe axis to the printed face, along -y_D
  double marker_tilt_rad = 0.0;       ///< face turned about x_M toward -z_D; |.| <= pi/3
  double plate_thickness_m = 0.0025;  ///< adapter depth behind the printed face
  int cylinder_segments = 32;         ///< facets per cylinder (silhouette error < 0.5% of r)
};

/// The instrument's rigid geometry: its triangle mesh in frame D and the fixed marker-to-tip
/// transform T_M_D (the paper's T_M^D). The renderer draws the mesh at any T_C_D; the
/// integrator composes T_C_D = T_C_E T_E_D with its own PSM end-effector-to-tip transform.
/// The constructor validates every dimension (std::invalid_argument naming the field).
class Instrument {
 public:
  Instrument(const InstrumentConfig& config, const Marker& marker);

  const InstrumentMesh& mesh() const { return mesh_; }
  /// Maps tip-frame coordinates into the marker frame: p_M = T_M_D * p_D.
  const Pose& T_M_D() const { return T_M_D_; }
  Pose T_D_M() const { return T_M_D_.inverse(); }
  /// The wrist frame W in D: origin at the shaft's front end on the probe axis, z_W along
  /// the shaft toward the tip (the shaft occupies z_W in [-shaft_length, 0]), x_W = x_D.
  /// A PSM's tool shaft runs along its end-effector frame's z: align E's z with z_W.
  const Pose& T_D_W() const { return T_D_W_; }
  const Marker& marker() const { return marker_; }
  const InstrumentConfig& config() const { return config_; }

 private:
  /// A closed cylinder along z of `frame` (in D) from z_from to z_to.
  void add_cylinder(const Pose& frame, double radius, double z_from, double z_to,
                    InstrumentMaterial material);
  void add_box_in_marker_frame();
  void add_quad(const std::array<Vec3, 4>& corners, const Vec3& normal,
                InstrumentMaterial material);

  InstrumentConfig config_;
  Marker marker_;
  Pose T_M_D_ = Pose::Identity();
  Pose T_D_W_ = Pose::Identity();
  InstrumentMesh mesh_;
};

}  // namespace endoscan::sim
