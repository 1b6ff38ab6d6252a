// Video files of rendered episodes, through OpenCV's VideoWriter (its FFMPEG backend).
//
// The file appears whole or not at all: frames go to a temporary file beside the target
// (same extension, so FFMPEG picks the same container), Finish() checks it and renames it
// onto the target through the io layer (io/file.h), and a VideoFile destroyed before
// Finish() removes it. The codec follows from
// the extension (CodecsFor) unless one is given; every failure to open is one InputError
// naming the file and what was tried, with the backend's own complaint (which would
// otherwise go to stderr) folded into the message.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

namespace asyncrl::io {

// The codecs tried for a file, by its extension, in order (FOURCCs):
//   .mp4 .m4v .mov  avc1 (H.264), mp4v (MPEG-4 Part 2)
//   .mkv            avc1, mp4v, MJPG
//   .avi            MJPG (Motion JPEG), mp4v
//   .webm           VP90, VP80
// Throws InputError naming the file for any other extension.
std::vector<std::string> CodecsFor(const std::string& path);

// "H.264 (avc1)", "Motion JPEG (MJPG)", ... ("XXXX" for one it does not know).
std::string CodecName(const std::string& fourcc);

struct VideoOptions {
  double fps = 30.0;                // > 0
  std::vector<std::string> codecs;  // FOURCCs to try in order; empty: CodecsFor(path)
  // When none of the codecs opens: Motion JPEG into <path without extension>.avi instead
  // (path() says which file it became). Off when the codec was asked for by name.
  bool fallback_to_mjpg_avi = true;
};

class VideoFile {
 public:
  // Opens a writer for RGB frames of `size` (width and height >= 2). Throws InputError
  // naming the path when its folder does not exist or cannot be written, the path is a
  // folder, the extension is unknown, fps is not positive, or no codec opens.
  VideoFile(const std::string& path, cv::Size size, const VideoOptions& options = {});
  ~VideoFile();  // removes the temporary file unless Finish() ran
  VideoFile(const VideoFile&) = delete;
  VideoFile& operator=(const VideoFile&) = delete;

  // Appends a CV_8UC3 frame in RGB order of the opened size (InternalError otherwise).
  void Write(const cv::Mat& rgb);
  // Closes the stream, reads the file back and commits it onto path() (io::CommitFile:
  // fsync, rename). Throws InputError when no frame was written, IoError naming path()
  // when the file holds fewer frames than were written (the encoder cannot report a full
  // disk or a file size limit: the errno is ENOSPC or EFBIG when that is what the file's
  // folder or the process's limit show, else EIO) or the commit fails. On every failure
  // the temporary file is removed and nothing appears under path().
  void Finish();

  const std::string& path() const { return path_; }      // the file it writes
  const std::string& fourcc() const { return fourcc_; }  // the codec that opened
  cv::Size size() const { return size_; }
  double fps() const { return fps_; }
  int64_t frames() const { return frames_; }
  bool fell_back() const { return fell_back_; }  // MJPG AVI instead of the asked-for file

 private:
  std::string path_;
  std::string temp_path_;
  std::string fourcc_;
  cv::Size size_;
  double fps_;
  int64_t frames_ = 0;
  bool fell_back_ = false;
  bool finished_ = false;
  cv::VideoWriter writer_;
  cv::Mat bgr_;  // conversion buffer, reused
};

}  // namespace asyncrl::io
