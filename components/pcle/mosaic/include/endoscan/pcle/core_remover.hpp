#pragma once
/// @file core_remover.hpp
/// Removal of the fibre bundle's fixed honeycomb from pCLE frames before registration.

#include <endoscan/core/status.hpp>

#include <opencv2/core.hpp>

namespace endoscan::pcle {

/// How the honeycomb is removed.
enum class CoreRemovalMethod {
  kNone,       ///< only converted to float (for comparison)
  kGaussian,   ///< Gaussian low-pass at the core spacing
  kFlatField,  ///< Gaussian low-pass, then divided by the low-passed flat field (dark removed)
};

/// Defaults measured on 300x300 frames with the simulator's bundle over tissue-paper
/// texture (tests/pcle/mosaic, CoreRemovalMethodsCompared).
struct CoreRemoverOptions {
  CoreRemovalMethod method = CoreRemovalMethod::kFlatField;
  /// Sigma of the low-pass (both methods); ~0.7 core spacings (1.72 px at a 300 px disc)
  /// suppresses the lattice while keeping the 2.5 um optical resolution.
  double gaussian_sigma_px = 1.2;
  /// kFlatField: the flat field keeps only structure finer than this (the honeycomb's moire
  /// and the transmission of single cores). 0: the whole normalised running mean, which also
  /// divides out vignetting but, over a short or one-directional path, the texture the path
  /// has not averaged out yet: a coarse pattern fixed to the frame (a raster's rows would
  /// leave stripes), worse than the vignetting it removes. The registrar's local
  /// normalisation takes care of coarse patterns instead.
  double flat_highpass_sigma_px = 3.0;
  int flat_min_frames = 24;  ///< before this many learnt frames, kGaussian is used instead
  int flat_window_frames = 256;     ///< running mean over about this many learnt frames
  int flat_update_every = 16;       ///< the flat field is rebuilt every this many frames
  /// Detector dark level, DN, subtracted before the division (a dark level divided by the
  /// flat field would be a honeycomb of its own). < 0: estimated from the running mean as
  /// the median of its pixels below dark_fraction of its median (the dark outside of the
  /// bundle's disc), if they are at least min_dark_share of the frame; else 0 (a frame
  /// inside the disc shows no dark, and its darkest pixels, between cores, are signal).
  double dark_level_dn = -1.0;
  double dark_fraction = 0.25;
  double min_dark_share = 0.02;
  double min_flat_signal_dn = 4.0;  ///< dimmer running mean (outside the disc): left as is
};

/// Turns a raw 8-bit pCLE frame into a float frame (DN) without the fixed fibre-core
/// pattern. The honeycomb is fixed to the frame, not to the tissue, so left in it pulls any
/// correlation toward zero shift, and toward whole lattice vectors at larger shifts. A
/// Gaussian low-pass removes the lattice frequency but not the moire that pixel sampling
/// folds down from it, nor the cores' varied transmission: both are a multiplicative
/// pattern fixed to the frame. kFlatField therefore divides the low-passed frame, minus the
/// dark level, by the low-passed flat field, estimated from the sequence itself: the
/// running mean of in-contact frames converges to the bundle response times the mean tissue
/// brightness, because the tissue moves and the pattern does not. Early in a sequence (fewer
/// than flat_min_frames learnt frames) it is kGaussian. Not thread-safe; one per stream.
class CoreRemover {
 public:
  explicit CoreRemover(const CoreRemoverOptions& options = {});

  /// raw: CV_8UC1; out: CV_32FC1 of the same size. learn: add raw to the running mean
  /// (pass false for dark or rejected frames so they do not spoil the flat field).
  core::Status apply(const cv::Mat& raw, cv::Mat& out, bool learn);
  void reset();  ///< forgets the flat field (a new bundle or probe)

  const cv::Mat& flat_field() const { return flat_; }  ///< CV_32F, empty until learnt
  int learnt_frames() const { return learnt_frames_; }
  const CoreRemoverOptions& options() const { return options_; }

 private:
  void learn(const cv::Mat& blurred);
  void rebuild_flat();
  double estimate_dark() const;
  void blur(const cv::Mat& in, cv::Mat& out) const;
  void divide_flat(const cv::Mat& blurred, cv::Mat& out) const;

  CoreRemoverOptions options_;
  cv::Mat raw_f_;
  cv::Mat blurred_;
  cv::Mat mean_;      ///< running mean of the low-passed frames
  cv::Mat scratch_;
  float dark_dn_ = 0.0F;
  cv::Mat flat_;
  cv::Mat inverse_flat_;
  int learnt_frames_ = 0;
};

}  // namespace endoscan::pcle
