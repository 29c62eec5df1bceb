#include "render/video_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

namespace rt {
namespace {

namespace fs = std::filesystem;

Image Solid(int width, int height, uint8_t shade) {
  Image image(width, height);
  for (size_t i = 0; i < image.rgba.size(); ++i) image.rgba[i] = (i % 4 == 3) ? 255 : shade;
  return image;
}

TEST(FindOnPath, FindsTheShellAndNotNonsense) {
  EXPECT_FALSE(FindOnPath("sh").empty());
  EXPECT_TRUE(FindOnPath("no-such-program-regiontrack-xyz").empty());
}

TEST(VideoWriter, WritesAnMp4) {
  if (FindOnPath("ffmpeg").empty()) GTEST_SKIP() << "ffmpeg is not on PATH";
  const fs::path path =
      fs::temp_directory_path() / ("regiontrack_video_" + std::to_string(::getpid()) + ".mp4");
  {
    VideoWriter video(path.string(), 64, 48, 25.0);
    for (int i = 0; i < 10; ++i) video.Write(Solid(64, 48, static_cast<uint8_t>(20 * i)));
    EXPECT_EQ(video.frames(), 10);
    video.Close();
    video.Close();  // idempotent
    EXPECT_THROW(video.Write(Solid(64, 48, 0)), std::runtime_error);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_GT(fs::file_size(path), 100u);
  fs::remove(path);
}

TEST(VideoWriter, RejectsBadSizes) {
  EXPECT_THROW(VideoWriter("/tmp/x.mp4", 63, 48, 25.0), std::invalid_argument);
  EXPECT_THROW(VideoWriter("/tmp/x.mp4", 64, 48, 0.0), std::invalid_argument);
  if (FindOnPath("ffmpeg").empty()) GTEST_SKIP() << "ffmpeg is not on PATH";
  const fs::path path =
      fs::temp_directory_path() / ("regiontrack_size_" + std::to_string(::getpid()) + ".mp4");
  VideoWriter video(path.string(), 64, 48, 25.0);
  EXPECT_THROW(video.Write(Solid(32, 48, 0)), std::invalid_argument);
  video.Write(Solid(64, 48, 0));
  video.Close();
  fs::remove(path);
}

TEST(VideoWriter, FailingFfmpegIsAnErrorNotACrash) {
  if (FindOnPath("ffmpeg").empty()) GTEST_SKIP() << "ffmpeg is not on PATH";
  // ffmpeg cannot open this output: writing then fails with EPIPE (no SIGPIPE death) or
  // closing reports its exit status
  EXPECT_THROW(
      {
        VideoWriter video("/nonexistent-regiontrack-dir/out.mp4", 64, 48, 25.0);
        for (int i = 0; i < 200; ++i) video.Write(Solid(64, 48, 0));
        video.Close();
      },
      std::runtime_error);
}

}  // namespace
}  // namespace rt
