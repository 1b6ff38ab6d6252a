#include "asyncrl/io/video.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/videoio.hpp>
#include <string>

#include "asyncrl/io/file.h"
#include "asyncrl/util/error.h"
#include "io/io_test_util.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;

VideoOptions Options(double fps, std::vector<std::string> codecs = {}, bool fallback = true) {
  VideoOptions o;
  o.fps = fps;
  o.codecs = std::move(codecs);
  o.fallback_to_mjpg_avi = fallback;
  return o;
}

fs::path Scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("asyncrl-video-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

int FilesIn(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++n;
  }
  return n;
}

// RGB frames: the first half red, the second half blue
cv::Mat Frame(int i, int n, cv::Size size) {
  return cv::Mat(size, CV_8UC3, i < n / 2 ? cv::Scalar(220, 20, 20) : cv::Scalar(20, 20, 220));
}

struct ReadBack {
  int frames = 0;
  cv::Size size;
  cv::Scalar first_bgr, last_bgr;
};

ReadBack Read(const std::string& path) {
  cv::VideoCapture cap(path);
  ReadBack r;
  cv::Mat m;
  while (cap.read(m)) {
    if (r.frames == 0) r.first_bgr = cv::mean(m);
    r.last_bgr = cv::mean(m);
    r.size = m.size();
    ++r.frames;
  }
  return r;
}

class VideoRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(VideoRoundTrip, FramesReadBackInCountSizeAndColour) {
  const fs::path dir = Scratch("rt");
  const std::string path = (dir / ("clip" + GetParam())).string();
  const cv::Size size(96, 64);
  const int n = 20;
  {
    VideoFile v(path, size, Options(25.0));
    EXPECT_EQ(v.path(), path);
    EXPECT_EQ(v.fourcc(), CodecsFor(path)[0]) << "the first codec of the extension should open here";
    EXPECT_FALSE(fs::exists(path)) << "the file appears only at Finish";
    for (int i = 0; i < n; ++i) v.Write(Frame(i, n, size));
    v.Finish();
    EXPECT_EQ(v.frames(), n);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_EQ(FilesIn(dir), 1) << "no temporary file left";
  const ReadBack r = Read(path);
  EXPECT_EQ(r.frames, n);
  EXPECT_EQ(r.size, size);
  // RGB in, BGR out of the decoder: red first (channel 2 of BGR), blue last (channel 0)
  EXPECT_GT(r.first_bgr[2], 150.0);
  EXPECT_LT(r.first_bgr[0], 80.0);
  EXPECT_GT(r.last_bgr[0], 150.0);
  EXPECT_LT(r.last_bgr[2], 80.0);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Video, VideoRoundTrip, ::testing::Values(".mp4", ".avi", ".mkv"),
                         [](const auto& info) { return info.param.substr(1); });

TEST(Video, CodecsFollowTheExtension) {
  EXPECT_EQ(CodecsFor("a.mp4"), (std::vector<std::string>{"avc1", "mp4v"}));
  EXPECT_EQ(CodecsFor("dir/a.AVI"), (std::vector<std::string>{"MJPG", "mp4v"}));
  EXPECT_THROW(CodecsFor("a.gif"), InputError);
  EXPECT_THROW(CodecsFor("noextension"), InputError);
  EXPECT_EQ(CodecName("avc1"), "H.264 (avc1)");
  EXPECT_EQ(CodecName("MJPG"), "Motion JPEG (MJPG)");
}

TEST(Video, UnwritablePlacesAreInputErrorsNamingThePath) {
  const cv::Size size(64, 48);
  for (const std::string path : {"/proc/asyncrl-cannot-write.mp4", "/nonexistent-asyncrl-dir/v.mp4"}) {
    try {
      VideoFile v(path, size);
      ADD_FAILURE() << "opened " << path;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(path));
  }
  const fs::path dir = Scratch("folder");
  EXPECT_THROW(VideoFile(dir.string(), size), InputError);  // a folder, not a file
}

TEST(Video, ACodecThatCannotOpenIsOneInputErrorAndLeavesNothing) {
  const fs::path dir = Scratch("codec");
  struct stat before {
  }, after{};
  ASSERT_EQ(::fstat(2, &before), 0);
  try {
    VideoFile v((dir / "v.mp4").string(), cv::Size(64, 48), Options(30.0, {"ZZZZ"}, false));
    ADD_FAILURE() << "opened with codec ZZZZ";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("ZZZZ"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
  }
  ASSERT_EQ(::fstat(2, &after), 0);
  EXPECT_EQ(before.st_ino, after.st_ino) << "stderr was not restored";
  EXPECT_EQ(before.st_dev, after.st_dev);
  EXPECT_EQ(FilesIn(dir), 0);
  fs::remove_all(dir);
}

TEST(Video, FallsBackToMotionJpegAvi) {
  const fs::path dir = Scratch("fallback");
  const cv::Size size(64, 48);
  {
    VideoFile v((dir / "v.mp4").string(), size, Options(30.0, {"ZZZZ"}));
    EXPECT_TRUE(v.fell_back());
    EXPECT_EQ(v.fourcc(), "MJPG");
    EXPECT_EQ(v.path(), (dir / "v.avi").string());
    for (int i = 0; i < 4; ++i) v.Write(Frame(i, 4, size));
    v.Finish();
  }
  EXPECT_FALSE(fs::exists(dir / "v.mp4"));
  EXPECT_EQ(Read((dir / "v.avi").string()).frames, 4);
  fs::remove_all(dir);
}

TEST(Video, AbandonedOrEmptyVideosLeaveNothing) {
  const fs::path dir = Scratch("abandon");
  const cv::Size size(64, 48);
  {
    VideoFile v((dir / "v.mp4").string(), size);
    for (int i = 0; i < 3; ++i) v.Write(Frame(i, 3, size));
  }  // no Finish: an error happened meanwhile
  EXPECT_EQ(FilesIn(dir), 0);
  {
    VideoFile v((dir / "v.avi").string(), size);
    EXPECT_THROW(v.Finish(), InputError);  // no frames
  }
  EXPECT_EQ(FilesIn(dir), 0);
  EXPECT_THROW(VideoFile((dir / "v.avi").string(), size, Options(0.0)), InputError);
  fs::remove_all(dir);
}

// frames that do not compress: a file that grows with every frame
cv::Mat Noise(int i, cv::Size size) {
  cv::Mat m(size, CV_8UC3);
  cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(255));
  m.at<cv::Vec3b>(0, 0) = cv::Vec3b(static_cast<uint8_t>(i), 0, 0);
  return m;
}

class VideoWriteFailure : public ::testing::TestWithParam<std::string> {};

// a failed commit (injected): one IoError naming the video, nothing left in the folder
TEST_P(VideoWriteFailure, AnInjectedFaultIsAnIoErrorAndLeavesNothing) {
  const fs::path dir = Scratch("fault");
  const std::string path = (dir / ("clip" + GetParam())).string();
  const cv::Size size(64, 48);
  for (const int error : {ENOSPC, EIO, EFBIG}) {
    const fault::Scoped faults({.path_glob = "clip.*", .error = error});
    VideoFile v(path, size, Options(25.0));
    for (int i = 0; i < 10; ++i) v.Write(Frame(i, 10, size));
    try {
      v.Finish();
      ADD_FAILURE() << "expected IoError";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()), testing::WriteError(path, error));
      EXPECT_EQ(e.path(), path);
    }
    EXPECT_EQ(FilesIn(dir), 0);
  }
  fs::remove_all(dir);
}

// the encoder cannot report a failed write: under a real file size limit (EFBIG from the
// kernel, which the encoder ignores) the short file is found by reading it back
TEST_P(VideoWriteFailure, AFileSizeLimitTheEncoderIgnoresIsFoundAndLeavesNothing) {
  const fs::path dir = Scratch("fsize");
  const std::string path = (dir / ("clip" + GetParam())).string();
  const std::string failure = testing::InChild({.file_size = 32 * 1024}, [&]() -> std::string {
    const cv::Size size(160, 120);
    VideoFile v(path, size, Options(25.0));
    for (int i = 0; i < 60; ++i) v.Write(Noise(i, size));
    try {
      v.Finish();
    } catch (const IoError& e) {
      return e.what() == testing::WriteError(path, EFBIG) ? "" : std::string("wrong message: ") + e.what();
    }
    return "no IoError";
  });
  EXPECT_EQ(failure, "");
  EXPECT_EQ(FilesIn(dir), 0);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Containers, VideoWriteFailure, ::testing::Values(".mp4", ".avi"),
                         [](const auto& info) { return info.param.substr(1); });

}  // namespace
}  // namespace asyncrl::io
