#include "asyncrl/io/video.h"

#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "asyncrl/io/file.h"
#include "asyncrl/util/error.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Whatever the process writes to stderr (fd 2) while it lives goes to a temporary file
// instead, readable by Text(). OpenCV's FFMPEG backend prints its reasons for refusing a
// codec there, one fprintf at a time; this turns them into part of one message. Not for
// use while other threads write to stderr.
class StderrCapture {
 public:
  StderrCapture() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    saved_ = file_ != nullptr ? ::dup(2) : -1;
    if (saved_ >= 0 && ::dup2(::fileno(file_), 2) < 0) {
      ::close(saved_);
      saved_ = -1;
    }
  }
  ~StderrCapture() {
    Restore();
    if (file_ != nullptr) std::fclose(file_);
  }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

  // Restores stderr and returns what was written meanwhile, lines joined by "; ", with
  // OpenCV's "OpenCV: " prefixes dropped.
  std::string Text() {
    Restore();
    if (file_ == nullptr) return "";
    std::rewind(file_);
    std::string raw;
    char buf[512];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, file_)) > 0) raw.append(buf, n);
    std::string out, line;
    const auto flush = [&] {
      if (line.rfind("OpenCV: ", 0) == 0) line.erase(0, 8);
      while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
      if (!line.empty()) out += (out.empty() ? "" : "; ") + line;
      line.clear();
    };
    for (char c : raw) {
      if (c == '\n')
        flush();
      else
        line += c;
    }
    flush();
    return out;
  }

 private:
  void Restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
    saved_ = -1;
  }
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

// Opens `writer` on `path` with one codec; the backend's complaints land in *why.
bool TryOpen(cv::VideoWriter& writer, const std::string& path, const std::string& fourcc, double fps, cv::Size size,
             std::string* why) {
  if (fourcc.size() != 4) {
    *why = "a FOURCC has four characters";
    return false;
  }
  const int code = cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]);
  StderrCapture capture;
  bool opened = false;
  try {
    opened = writer.open(path, cv::CAP_FFMPEG, code, fps, size, true);
    // without FFMPEG, OpenCV's own Motion JPEG writer still makes .avi files
    if (!opened && fourcc == "MJPG" && Lower(fs::path(path).extension().string()) == ".avi") {
      opened = writer.open(path, cv::CAP_OPENCV_MJPEG, code, fps, size, true);
    }
  } catch (const cv::Exception& e) {
    opened = false;
    *why = e.what();
  }
  const std::string said = capture.Text();
  if (!opened) {
    std::error_code ec;
    fs::remove(path, ec);  // a backend may leave an empty file behind
    if (why->empty()) *why = said.empty() ? "the backend gave no reason" : said;
  }
  return opened;
}

// The frames a video file holds, by reading it back (grab decodes without converting).
int64_t CountFrames(const std::string& path) {
  StderrCapture capture;  // a damaged file makes the backend complain; the count says it
  cv::VideoCapture cap;
  int64_t n = 0;
  try {
    if (cap.open(path)) {
      while (cap.grab()) ++n;
    }
  } catch (const cv::Exception&) {
    // a file the backend throws on holds no more frames than it could read
  }
  cap.release();
  capture.Text();
  return n;
}

// Why the encoder's file came out short, as the encoder itself cannot say: the process's
// file size limit reached (EFBIG), its filesystem full (ENOSPC), else an I/O error.
int GuessWriteError(const std::string& path) {
  constexpr uint64_t kSlack = 1 << 20;  // an encoder's pending packets and trailer
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  rlimit limit{};
  if (!ec && ::getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
      size + kSlack >= limit.rlim_cur) {
    return EFBIG;
  }
  struct statvfs fs_stat {};
  const fs::path dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
  if (::statvfs(dir.c_str(), &fs_stat) == 0) {
    const uint64_t free_bytes = static_cast<uint64_t>(::geteuid() == 0 ? fs_stat.f_bfree : fs_stat.f_bavail) *
                                static_cast<uint64_t>(fs_stat.f_frsize);
    if (free_bytes < kSlack) return ENOSPC;
  }
  return EIO;
}

}  // namespace

std::vector<std::string> CodecsFor(const std::string& path) {
  const std::string ext = Lower(fs::path(path).extension().string());
  if (ext == ".mp4" || ext == ".m4v" || ext == ".mov") return {"avc1", "mp4v"};
  if (ext == ".mkv") return {"avc1", "mp4v", "MJPG"};
  if (ext == ".avi") return {"MJPG", "mp4v"};
  if (ext == ".webm") return {"VP90", "VP80"};
  throw InputError("video '" + path + "': unknown extension '" + ext + "' (use .mp4, .avi, .mkv, .mov or .webm)");
}

std::string CodecName(const std::string& fourcc) {
  const char* name = nullptr;
  if (fourcc == "avc1" || fourcc == "H264" || fourcc == "h264")
    name = "H.264";
  else if (fourcc == "mp4v" || fourcc == "FMP4")
    name = "MPEG-4 Part 2";
  else if (fourcc == "XVID")
    name = "MPEG-4 Part 2 (Xvid)";
  else if (fourcc == "MJPG")
    name = "Motion JPEG";
  else if (fourcc == "VP80")
    name = "VP8";
  else if (fourcc == "VP90")
    name = "VP9";
  return name == nullptr ? fourcc : std::string(name) + " (" + fourcc + ")";
}

VideoFile::VideoFile(const std::string& path, cv::Size size, const VideoOptions& options)
    : path_(path), size_(size), fps_(options.fps) {
  const std::string what = "video '" + path + "'";
  if (!(options.fps > 0.0)) throw InputError(Format(what, ": frames per second must be positive, got ", options.fps));
  ASYNCRL_CHECK(size.width >= 2 && size.height >= 2, "frame size ", size.width, "x", size.height);
  const std::vector<std::string> codecs = options.codecs.empty() ? CodecsFor(path) : options.codecs;
  std::error_code ec;
  const fs::path target(path);
  if (target.filename().empty()) throw InputError(what + ": not a file name");
  if (fs::is_directory(target, ec)) throw InputError(what + " is a folder");
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) throw InputError(what + ": folder '" + dir.string() + "' does not exist");
  const auto temp_for = [&](const fs::path& file) {
    std::string name = ".";  // built piecewise: GCC 12 warns falsely on "." + std::string&&
    name += file.stem().string();
    name += ".partial-";
    name += std::to_string(::getpid());
    name += file.extension().string();
    return (dir / name).string();
  };
  // a probe, rather than access(): root passes access() on folders it still cannot write
  if (const int e = ProbeWritableDir(dir.string())) {
    throw InputError(what + ": cannot write to folder '" + dir.string() + "': " + std::strerror(e));
  }
  std::string tried;
  for (const auto& fourcc : codecs) {
    std::string why;
    const std::string temp = temp_for(target);
    if (TryOpen(writer_, temp, fourcc, fps_, size_, &why)) {
      temp_path_ = temp;
      fourcc_ = fourcc;
      return;
    }
    tried += (tried.empty() ? "" : ", ") + fourcc + " (" + why + ")";
  }
  if (options.fallback_to_mjpg_avi) {
    fs::path avi = target;
    avi.replace_extension(".avi");
    std::string why;
    const std::string temp = temp_for(avi);
    if (TryOpen(writer_, temp, "MJPG", fps_, size_, &why)) {
      path_ = avi.string();
      temp_path_ = temp;
      fourcc_ = "MJPG";
      fell_back_ = true;
      return;
    }
    tried += ", MJPG into " + avi.string() + " (" + why + ")";
  }
  throw InputError(what + ": no video writer opens for it; tried " + tried);
}

VideoFile::~VideoFile() {
  if (finished_) return;
  if (writer_.isOpened()) writer_.release();
  std::error_code ec;
  if (!temp_path_.empty()) fs::remove(temp_path_, ec);
}

void VideoFile::Write(const cv::Mat& rgb) {
  ASYNCRL_CHECK(!finished_, "Write after Finish");
  ASYNCRL_CHECK(rgb.type() == CV_8UC3 && rgb.cols == size_.width && rgb.rows == size_.height, "frame ", rgb.cols, "x",
                rgb.rows, " type ", rgb.type(), ", the video is ", size_.width, "x", size_.height, " CV_8UC3");
  cv::cvtColor(rgb, bgr_, cv::COLOR_RGB2BGR);
  writer_.write(bgr_);
  ++frames_;
}

void VideoFile::Finish() {
  ASYNCRL_CHECK(!finished_, "Finish twice");
  finished_ = true;  // every way out below removes the temporary itself
  writer_.release();
  std::error_code ec;
  if (frames_ == 0) {
    fs::remove(temp_path_, ec);
    throw InputError("video '" + path_ + "': no frames to write");
  }
  // the encoder cannot report a failed write (a full disk, a file size limit): the file
  // is read back, and one that holds fewer frames than were written is not kept
  const int64_t readable = CountFrames(temp_path_);
  if (readable < frames_) {
    const int error_number = GuessWriteError(temp_path_);
    fs::remove(temp_path_, ec);
    ThrowIoError(path_, error_number, "write",
                 error_number == EIO ? Format("the encoder's file holds ", readable, " of ", frames_, " frames") : "");
  }
  CommitFile(temp_path_, path_);
}

}  // namespace asyncrl::io
