#include "render/video_writer.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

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
  const Mp4Inspection mp4 = InspectMp4(path.string());
  EXPECT_EQ(mp4.problem, "");
  EXPECT_EQ(mp4.video_frames, 10);
  fs::remove(path);
}

/// `bytes` as a file under the temporary directory; returns its path.
std::string WriteBytes(const std::string& name, const std::string& bytes) {
  const fs::path path =
      fs::temp_directory_path() / ("regiontrack_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path.string();
}

/// One MP4 box: 32-bit size, type, payload.
std::string Box(const std::string& type, const std::string& payload) {
  const uint32_t size = static_cast<uint32_t>(8 + payload.size());
  std::string out;
  for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((size >> shift) & 0xff);
  return out + type + payload;
}

std::string Word(uint32_t value) {
  std::string out;
  for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((value >> shift) & 0xff);
  return out;
}

TEST(InspectMp4, FindsTheBoxesAndTheVideoTracksFrameCount) {
  const std::string ftyp = Box("ftyp", "isom" + Word(512));
  const std::string hdlr = Box("hdlr", Word(0) + Word(0) + "vide" + std::string(12, '\0'));
  const std::string stsz = Box("stsz", Word(0) + Word(0) + Word(42));
  const std::string moov =
      Box("moov", Box("trak", Box("mdia", hdlr + Box("minf", Box("stbl", stsz)))));
  const std::string mdat = Box("mdat", std::string(100, 'x'));
  Mp4Inspection whole = InspectMp4(WriteBytes("whole.mp4", ftyp + mdat + moov));
  EXPECT_EQ(whole.problem, "");
  EXPECT_EQ(whole.video_frames, 42);

  const std::string full = ftyp + mdat + moov;
  struct Bad {
    std::string bytes, problem;
  };
  for (const Bad& bad : std::initializer_list<Bad>{
           {"", "is empty"},
           {ftyp + mdat, "no 'moov'"},
           {ftyp + moov, "no 'mdat'"},
           {mdat + ftyp + moov, "does not start with an MP4 'ftyp'"},
           {full.substr(0, full.size() - 5), "cut off"},
           {full.substr(0, ftyp.size() + 50), "cut off"},
           {ftyp + "abc", "cut off"},
       }) {
    const Mp4Inspection m = InspectMp4(WriteBytes("bad.mp4", bad.bytes));
    EXPECT_NE(m.problem.find(bad.problem), std::string::npos)
        << "'" << m.problem << "' for " << bad.bytes.size() << " bytes";
  }
  EXPECT_NE(InspectMp4("/nonexistent-regiontrack/x.mp4").problem, "");
  const std::string audio =
      Box("moov", Box("trak", Box("mdia", Box("hdlr", Word(0) + Word(0) + "soun" + Word(0)) +
                                              Box("minf", Box("stbl", stsz)))));
  EXPECT_EQ(InspectMp4(WriteBytes("audio.mp4", ftyp + mdat + audio)).video_frames, -1);
  fs::remove(WriteBytes("whole.mp4", ""));
  fs::remove(WriteBytes("bad.mp4", ""));
  fs::remove(WriteBytes("audio.mp4", ""));
}

// an ffmpeg that exits 0 but writes nothing: Close() says so
TEST(VideoWriter, AnFfmpegThatWritesNothingIsAnError) {
  const fs::path bin =
      fs::temp_directory_path() / ("regiontrack_fake_" + std::to_string(::getpid()));
  fs::create_directories(bin);
  std::ofstream(bin / "ffmpeg") << "#!/bin/sh\ncat > /dev/null\nexit 0\n";
  fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
  const std::string saved = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", (bin.string() + ":" + saved).c_str(), 1);
  const std::string path = WriteBytes("nothing.mp4", "");
  std::string error;
  try {
    VideoWriter video(path, 64, 48, 25.0);
    for (int i = 0; i < 3; ++i) video.Write(Solid(64, 48, 0));
    video.Close();
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(error.find("is empty"), std::string::npos) << error;
  fs::remove_all(bin);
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
