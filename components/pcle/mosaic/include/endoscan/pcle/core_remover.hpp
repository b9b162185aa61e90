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
  kFlatField,  ///< flat field learnt from the sequence divided out, then mild smoothing
};

/// Defaults measured on 300x300 frames with the simulator's bundle (spacing ~1.7 px) over
/// tissue-paper texture: the flat field leaves the least zero-shift pull (tests/pcle/mosaic).
struct CoreRemoverOptions {
  CoreRemovalMethod method = CoreRemovalMethod::kGaussian;
  /// kGaussian: sigma of the low-pass; ~0.7 core spacings (1.72 px at a 300 px disc)
  /// suppresses the lattice while keeping the 2.5 um optical resolution.
  double gaussian_sigma_px = 1.2;
  /// kFlatField: the flat field keeps only structure finer than this (the honeycomb and its
  /// moire); coarser structure of the running mean is texture that has not averaged out yet.
  /// 0: the whole running mean (normalised to its mean) is the flat field, which also
  /// divides out vignetting.
  double flat_highpass_sigma_px = 0.0;
  int flat_min_frames = 24;  ///< before this many learnt frames, kGaussian is used instead
  double smooth_sigma_px = 0.8;     ///< kFlatField: mild smoothing after the division
  int flat_window_frames = 256;     ///< running mean over about this many learnt frames
  int flat_update_every = 8;        ///< the flat field is rebuilt every this many frames
  double min_flat_signal_dn = 4.0;  ///< darker running mean (outside the disc): left as is
};

/// Turns a raw 8-bit pCLE frame into a float frame (DN) without the fixed fibre-core
/// pattern. The honeycomb is fixed to the frame, not to the tissue, so left in it pulls any
/// correlation toward zero shift. With kFlatField the pattern is estimated from the
/// sequence itself: the running mean of in-contact frames converges to the bundle response
/// times the mean tissue brightness; its fine (high-pass) part is the honeycomb, which is
/// divided out, followed by a mild Gaussian. Early in a sequence (few learnt frames) the
/// flat field is weaker, never wrong by more than the texture's own fine structure.
/// Not thread-safe; one instance per stream.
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
  void learn(const cv::Mat& raw_f);
  void rebuild_flat();

  CoreRemoverOptions options_;
  cv::Mat raw_f_;
  cv::Mat mean_;
  cv::Mat flat_;
  int learnt_frames_ = 0;
};

}  // namespace endoscan::pcle
