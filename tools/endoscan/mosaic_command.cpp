// `endoscan mosaic`: the offline mosaic of a recorded pCLE sequence (a directory of frames or
// a video) and the per-frame track, so a recording can be mosaicked and checked without DDS.
#include "commands.hpp"

#include "endoscan/core/logging.hpp"
#include "endoscan/pcle/mosaicker.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct MosaicCliOptions {
  std::string input;
  double fov_um = 240.0;
  std::string out_image;
  std::string out_track;
  bool no_drift_correction = false;
  long max_frames = 0;      // 0: every frame
  double fps_hz = 80.0;     // only for the frame stamps and the progress lines' recording time
  double progress_s = 2.0;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

std::shared_ptr<spdlog::logger> mosaic_log() { return core::logger("mosaic"); }

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

bool is_image_file(const fs::directory_entry& entry) {
  static const std::array<std::string, 7> kExtensions = {".png", ".tif", ".tiff", ".jpg",
                                                         ".jpeg", ".bmp", ".pgm"};
  const std::string ext = lower(entry.path().extension().string());
  return entry.is_regular_file() && std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end();
}

/// One input frame as read; `image` is empty when it could not be decoded (`problem` says why).
struct InputFrame {
  cv::Mat image;
  std::string name;
  std::string problem;
};

/// The input in order: the image files of a directory sorted by name (byte order, so
/// frame_10 sorts before frame_9 unless the numbers are zero-padded), or a video's frames.
/// An undecodable file is returned as an empty frame, so the sequence goes on after it.
class FrameSource {
 public:
  core::Status open(const std::string& input, long max_frames);
  bool next(InputFrame* frame);
  long total() const { return total_; }  ///< -1 when the video does not say
  const std::string& kind() const { return kind_; }

 private:
  core::Status open_directory(const fs::path& directory);
  core::Status open_video(const std::string& path);
  void read_file(const fs::path& path, InputFrame* frame) const;

  std::vector<fs::path> files_;
  cv::VideoCapture video_;
  bool is_video_ = false;
  long index_ = 0;
  long total_ = -1;
  long max_frames_ = 0;
  std::string kind_;
};

core::Status FrameSource::open(const std::string& input, long max_frames) {
  max_frames_ = max_frames;
  std::error_code error;
  if (fs::is_directory(input, error)) return open_directory(input);
  if (!fs::exists(input, error)) {
    return core::Status::error("--input '" + input + "': no such file or directory; pass a directory of frames or a video file");
  }
  return open_video(input);
}

core::Status FrameSource::open_directory(const fs::path& directory) {
  std::error_code error;
  long ignored = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(directory, error)) {
    if (is_image_file(entry)) files_.push_back(entry.path());
    else ++ignored;
  }
  if (error) return core::Status::error("--input '" + directory.string() + "': cannot list it (" + error.message() + ")");
  if (files_.empty()) {
    return core::Status::error("--input '" + directory.string() +
                               "' holds no image files (.png .tif .tiff .jpg .jpeg .bmp .pgm); pass the frames' directory or a video");
  }
  std::sort(files_.begin(), files_.end(), [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  if (ignored > 0) mosaic_log()->info("{}: {} entries that are not image files ignored", directory.string(), ignored);
  total_ = static_cast<long>(files_.size());
  if (max_frames_ > 0) total_ = std::min(total_, max_frames_);
  kind_ = "directory of " + std::to_string(files_.size()) + " image files";
  return core::Status::ok();
}

core::Status FrameSource::open_video(const std::string& path) {
  is_video_ = true;
  if (!video_.open(path)) {
    return core::Status::error("--input '" + path +
                               "': OpenCV cannot open it as a video; pass a directory of frames instead, or convert the "
                               "video (e.g. MJPG in .avi)");
  }
  const auto count = static_cast<long>(video_.get(cv::CAP_PROP_FRAME_COUNT));
  total_ = count > 0 ? count : -1;
  if (max_frames_ > 0) total_ = total_ > 0 ? std::min(total_, max_frames_) : max_frames_;
  kind_ = "video (" + video_.getBackendName() + ")";
  return core::Status::ok();
}

bool FrameSource::next(InputFrame* frame) {
  if (max_frames_ > 0 && index_ >= max_frames_) return false;
  *frame = InputFrame{};
  if (is_video_) {
    if (!video_.read(frame->image)) return false;
    frame->name = "video frame " + std::to_string(index_);
  } else {
    if (index_ >= static_cast<long>(files_.size())) return false;
    read_file(files_[static_cast<std::size_t>(index_)], frame);
  }
  ++index_;
  return true;
}

void FrameSource::read_file(const fs::path& path, InputFrame* frame) const {
  frame->name = path.filename().string();
  try {
    frame->image = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    frame->problem = e.what();
  }
  if (frame->image.empty() && frame->problem.empty()) frame->problem = "not a decodable image";
}

/// Frames as the mosaicker wants them: mono8. Colour becomes grey (BGR weights). Frames of
/// more than 8 bits share one scale fixed by the first of them, so brightness stays
/// comparable across the sequence: 16-bit integers are divided by 2^(b-8), b the number of
/// bits the first frame's maximum needs (at least 8; 12-bit data in 16-bit files uses the
/// full 8-bit range); float frames are scaled so the first frame's maximum becomes 255.
/// Values above the range saturate.
class GreyConverter {
 public:
  cv::Mat convert(const cv::Mat& image);

 private:
  double scale_for(const cv::Mat& grey) const;
  std::optional<double> scale_;
};

cv::Mat GreyConverter::convert(const cv::Mat& image) {
  cv::Mat grey = image;
  if (image.depth() != CV_8U && image.depth() != CV_16U && image.depth() != CV_32F) image.convertTo(grey, CV_32F);
  if (grey.channels() == 3) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  if (grey.channels() == 4) cv::cvtColor(grey, grey, cv::COLOR_BGRA2GRAY);
  if (grey.channels() != 1) return {};  // the mosaicker reports it as bad input
  if (grey.depth() == CV_8U) return grey;
  if (!scale_) {
    scale_ = scale_for(grey);
    mosaic_log()->info("frames have more than 8 bits: scaled by {:.6g} to 8 bits", *scale_);
  }
  cv::Mat out;
  grey.convertTo(out, CV_8U, *scale_);
  return out;
}

double GreyConverter::scale_for(const cv::Mat& grey) const {
  double max_value = 0.0;
  cv::minMaxLoc(grey, nullptr, &max_value);
  if (grey.depth() != CV_16U) return max_value > 0.0 ? 255.0 / max_value : 1.0;
  int bits = 8;
  while (bits < 16 && max_value >= std::ldexp(1.0, bits)) ++bits;
  return std::ldexp(1.0, 8 - bits);
}

/// The track file, written row by row so a long input needs no memory for it.
class TrackWriter {
 public:
  TrackWriter() = default;
  TrackWriter(const TrackWriter&) = delete;
  TrackWriter& operator=(const TrackWriter&) = delete;
  ~TrackWriter() {
    if (file_ != nullptr) std::fclose(file_);
  }
  core::Status open(const std::string& path);
  void write(long frame, const pcle::MosaicStep& step);
  core::Status close();

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

core::Status TrackWriter::open(const std::string& path) {
  path_ = path;
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    return core::Status::error("--track '" + path + "': cannot write it; check that its directory exists and is writable");
  }
  std::fprintf(file_, "frame,x_px,y_px,ncc,valid\n");
  return core::Status::ok();
}

void TrackWriter::write(long frame, const pcle::MosaicStep& step) {
  std::fprintf(file_, "%ld,%.3f,%.3f,%.4f,%d\n", frame, step.x_px, step.y_px, step.ncc, step.valid ? 1 : 0);
}

core::Status TrackWriter::close() {
  const bool ok = file_ != nullptr && std::ferror(file_) == 0 && std::fclose(file_) == 0;
  file_ = nullptr;
  return ok ? core::Status::ok() : core::Status::error("--track '" + path_ + "': writing failed (disk full?)");
}

/// A progress line every `period_s` or every 10 % of a known total, whichever comes first.
class Progress {
 public:
  Progress(long total, double period_s, double fps_hz) : total_(total), period_s_(period_s), fps_hz_(fps_hz) {}
  void update(long done, long valid);
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  long total_;
  double period_s_;
  double fps_hz_;  // the recording's rate: how far into the recording `done` frames are
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
  long next_tenth_ = 1;
};

void Progress::update(long done, long valid) {
  const Clock::time_point now = Clock::now();
  const bool tenth = total_ > 0 && done * 10 >= next_tenth_ * total_;
  if (!tenth && std::chrono::duration<double>(now - last_).count() < period_s_) return;
  while (total_ > 0 && done * 10 >= next_tenth_ * total_) ++next_tenth_;
  last_ = now;
  const double fps = static_cast<double>(done) / std::max(1e-9, elapsed_s());
  const double recording_s = static_cast<double>(done) / fps_hz_;
  if (total_ > 0) {
    mosaic_log()->info("progress: {}/{} frames ({:.0f} %), {} valid, {:.1f} s of recording, {:.0f} frames/s", done,
                       total_, 100.0 * static_cast<double>(done) / static_cast<double>(total_), valid, recording_s, fps);
  } else {
    mosaic_log()->info("progress: {} frames, {} valid, {:.1f} s of recording, {:.0f} frames/s", done, valid,
                       recording_s, fps);
  }
}

/// Feeds the frames to one Mosaicker, created at the first decoded frame (its size is the
/// sequence's), and keeps the counts for the summary.
class MosaicRun {
 public:
  MosaicRun(const MosaicCliOptions& options, TrackWriter* track) : options_(options), track_(track) {}
  void process(const InputFrame& frame);
  core::Status write_mosaic(const std::string& path);
  void print_summary(double elapsed_s) const;
  long frames() const { return frames_; }
  long valid() const { return valid_; }

 private:
  pcle::MosaicStep step_for(const InputFrame& frame, const cv::Mat& grey);
  void create_mosaicker(const cv::Mat& grey);
  void count(const InputFrame& frame, const pcle::MosaicStep& step);
  void warn_bad_input(const InputFrame& frame, const pcle::MosaicStep& step) const;

  MosaicCliOptions options_;
  TrackWriter* track_;
  GreyConverter converter_;
  std::unique_ptr<pcle::Mosaicker> mosaicker_;
  pcle::MosaicStep last_;         // the position held for frames that never reach the mosaicker
  std::map<std::string, long> statuses_;
  long frames_ = 0;
  long valid_ = 0;
  long corrections_ = 0;
  cv::Size written_px_;
};

void MosaicRun::process(const InputFrame& frame) {
  const cv::Mat grey = frame.image.empty() ? cv::Mat() : converter_.convert(frame.image);
  pcle::MosaicStep step = step_for(frame, grey);
  track_->write(frames_, step);
  count(frame, step);
  ++frames_;
}

pcle::MosaicStep MosaicRun::step_for(const InputFrame& frame, const cv::Mat& grey) {
  if (frame.image.empty()) {
    pcle::MosaicStep held = last_;
    held.valid = false;
    held.ncc = 0.0;
    held.drift_corrected = false;
    return held;
  }
  if (!mosaicker_) create_mosaicker(grey);
  const auto stamp_ns = static_cast<std::int64_t>(std::llround(1e9 * static_cast<double>(frames_) / options_.fps_hz));
  last_ = mosaicker_->process(grey, stamp_ns);
  return last_;
}

void MosaicRun::create_mosaicker(const cv::Mat& grey) {
  pcle::MosaickerOptions options;
  options.frame_width_px = grey.cols;
  options.frame_height_px = grey.rows;
  options.fov_um = options_.fov_um;
  options.drift_correction = !options_.no_drift_correction;
  mosaicker_ = std::make_unique<pcle::Mosaicker>(options);
  mosaic_log()->info("frames {}x{} px, {:.4g} um/px (--fov-um {:g} across the width), drift correction {}",
                     grey.cols, grey.rows, mosaicker_->um_per_px(), options_.fov_um,
                     options.drift_correction ? "on" : "off");
}

void MosaicRun::count(const InputFrame& frame, const pcle::MosaicStep& step) {
  const std::string status = frame.image.empty() ? "unreadable" : pcle::to_string(step.status);
  ++statuses_[status];
  valid_ += step.valid ? 1 : 0;
  corrections_ += step.loop_closure ? 1 : 0;
  if (frame.image.empty()) {
    mosaic_log()->warn("frame {} ({}): cannot read it ({}): row written with valid 0", frames_, frame.name, frame.problem);
  } else if (step.status == pcle::MosaicStatus::kBadInput) {
    warn_bad_input(frame, step);
  } else if (!step.valid && step.status != pcle::MosaicStatus::kFirstFrame) {
    mosaic_log()->debug("frame {} ({}): {}: {}", frames_, frame.name, status, step.message);
  }
}

void MosaicRun::warn_bad_input(const InputFrame& frame, const pcle::MosaicStep& step) const {
  const pcle::MosaickerOptions& expected = mosaicker_->options();
  if (frame.image.cols != expected.frame_width_px || frame.image.rows != expected.frame_height_px) {
    mosaic_log()->warn("frame {} ({}): {} x {} px, not {} x {} like the first frame: not used, row written with valid 0",
                       frames_, frame.name, frame.image.cols, frame.image.rows, expected.frame_width_px,
                       expected.frame_height_px);
  } else {
    mosaic_log()->warn("frame {} ({}): not used ({}), row written with valid 0", frames_, frame.name, step.message);
  }
}

/// Only the part frames were blended into is written: the canvas keeps a growth margin.
core::Status MosaicRun::write_mosaic(const std::string& path) {
  const cv::Rect seen = cv::boundingRect(mosaicker_->canvas().coverage());
  if (!cv::imwrite(path, mosaicker_->canvas_image()(seen))) {
    return core::Status::error("--out '" + path + "': writing the mosaic failed; check the disk and the path");
  }
  written_px_ = seen.size();
  const cv::Point2d origin_px = mosaicker_->canvas_origin_px() - cv::Point2d(seen.tl());
  mosaic_log()->info("{}: the first frame's centre (track 0, 0) is at ({:.1f}, {:.1f}) px", path, origin_px.x, origin_px.y);
  return core::Status::ok();
}

void MosaicRun::print_summary(double elapsed_s) const {
  std::string counts;
  for (const auto& [status, n] : statuses_) counts += (counts.empty() ? "" : ", ") + status + " " + std::to_string(n);
  mosaic_log()->info("frames by status: {}; {:.0f} frames/s", counts, static_cast<double>(frames_) / std::max(1e-9, elapsed_s));
  const cv::Size size = written_px_;
  const double mm_per_px = mosaicker_ ? mosaicker_->um_per_px() / 1000.0 : 0.0;
  std::printf("mosaic: %ld frames, %ld valid, %ld drift corrections; mosaic %dx%d px = %.3fx%.3f mm; wrote %s, %s\n",
              frames_, valid_, corrections_, size.width, size.height, size.width * mm_per_px, size.height * mm_per_px,
              options_.out_image.c_str(), options_.out_track.c_str());
}

/// Refuses outputs that would fail only after a long run: an image format OpenCV cannot
/// write or a directory that does not exist or is read-only.
core::Status check_image_output(const std::string& path) {
  if (!cv::haveImageWriter(path)) {
    return core::Status::error("--out '" + path + "': OpenCV cannot write this format; use .png or .tif");
  }
  const fs::path parent = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  if (access(parent.c_str(), W_OK) != 0) {
    return core::Status::error("--out '" + path + "': directory '" + parent.string() +
                               "' does not exist or is not writable; create it or choose another path");
  }
  return core::Status::ok();
}

int run_mosaic(const MosaicCliOptions& options) {
  if (core::Status s = check_image_output(options.out_image); !s) return fail(s.message());
  FrameSource source;
  if (core::Status s = source.open(options.input, options.max_frames); !s) return fail(s.message());
  TrackWriter track;
  if (core::Status s = track.open(options.out_track); !s) return fail(s.message());
  mosaic_log()->info("{}: {}, {} frames", options.input, source.kind(),
                     source.total() > 0 ? std::to_string(source.total()) : "?");
  MosaicRun run(options, &track);
  Progress progress(source.total(), options.progress_s, options.fps_hz);
  InputFrame frame;
  while (source.next(&frame)) {
    run.process(frame);
    progress.update(run.frames(), run.valid());
  }
  if (core::Status s = track.close(); !s) return fail(s.message());
  if (run.frames() == 0) return fail("--input '" + options.input + "': no frame could be read from it");
  if (run.valid() == 0) return fail("no frame was usable (all unreadable, dark or of the wrong size): no mosaic written");
  if (core::Status s = run.write_mosaic(options.out_image); !s) return fail(s.message());
  run.print_summary(progress.elapsed_s());
  return 0;
}

}  // namespace

void add_mosaic_command(CLI::App& app, Action* action) {
  auto options = std::make_shared<MosaicCliOptions>();
  CLI::App* cmd = app.add_subcommand("mosaic", "Mosaic of a recorded pCLE sequence (directory of frames or video) and its track");
  cmd->add_option("--input", options->input,
                  "Directory of frames (.png .tif .tiff .jpg .jpeg .bmp .pgm, sorted by file name in byte order, "
                  "not natural order: zero-pad the numbers) or a video file OpenCV can decode. Colour frames become "
                  "grey; 16-bit frames are divided by 2^(b-8), b the bits of the first frame's maximum (float: its maximum -> 255)")
      ->required();
  cmd->add_option("--fov-um", options->fov_um, "Field of view across the frame width, um (sets um per px)")
      ->check(CLI::Range(1.0, 100000.0));
  cmd->add_option("--out", options->out_image, "Mosaic image (8-bit grey, e.g. mosaic.png)")->required();
  cmd->add_option("--track", options->out_track,
                  "CSV, one row per input frame: frame,x_px,y_px,ncc,valid; x/y of the frame's centre relative to "
                  "the first usable frame, input px, x right, y down; invalid rows hold the last position")
      ->required();
  cmd->add_flag("--no-drift-correction", options->no_drift_correction,
                "Only consecutive registration (no loop closures against earlier frames)");
  cmd->add_option("--max-frames", options->max_frames, "Use at most this many frames (0: all)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--fps", options->fps_hz, "Frame rate of the recording, Hz (frame stamps and progress lines only)")
      ->check(CLI::Range(0.1, 100000.0));
  cmd->add_option("--progress-s", options->progress_s, "Progress line at least this often, s (also every 10 %)")
      ->check(CLI::Range(0.01, 3600.0));
  cmd->callback([options, action] { *action = [options] { return run_mosaic(*options); }; });
}

}  // namespace endoscan::cli
