#include "render/png_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

namespace rt {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("regiontrack_png_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Image Noise(int width, int height, unsigned seed) {
  Image image(width, height);
  std::mt19937 random(seed);
  for (uint8_t& byte : image.rgba) byte = static_cast<uint8_t>(random() & 0xff);
  return image;
}

TEST(Png, RoundTripIsExact) {
  const fs::path dir = TempDir("roundtrip");
  const Image image = Noise(37, 23, 1);  // odd sizes, random alpha
  const std::string path = (dir / "noise.png").string();
  WritePng(image, path);
  const Image back = ReadPng(path);
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 23);
  EXPECT_EQ(back.rgba, image.rgba);
  EXPECT_EQ(back.At(5, 7), image.At(5, 7));
  fs::remove_all(dir);
}

TEST(Png, OverwritesAtomicallyAndLeavesNoTemporaryFile) {
  const fs::path dir = TempDir("atomic");
  const std::string path = (dir / "frame.png").string();
  WritePng(Noise(8, 8, 2), path);
  const Image second = Noise(16, 4, 3);
  WritePng(second, path);
  EXPECT_EQ(ReadPng(path).rgba, second.rgba);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "frame.png");
  }
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(Png, ErrorsNameThePath) {
  const std::string missing_dir = "/nonexistent-regiontrack-dir/frame.png";
  try {
    WritePng(Noise(4, 4, 4), missing_dir);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing_dir), std::string::npos) << e.what();
  }
  EXPECT_THROW(WritePng(Image(), "/tmp/empty.png"), std::runtime_error);

  const fs::path dir = TempDir("errors");
  const std::string not_png = (dir / "text.png").string();
  std::ofstream(not_png) << "this is not a png file";
  try {
    ReadPng(not_png);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(not_png), std::string::npos) << e.what();
  }
  // a truncated PNG fails cleanly too
  const std::string truncated = (dir / "truncated.png").string();
  WritePng(Noise(64, 64, 5), truncated);
  fs::resize_file(truncated, fs::file_size(truncated) / 2);
  EXPECT_THROW(ReadPng(truncated), std::runtime_error);
  EXPECT_THROW(ReadPng((dir / "absent.png").string()), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rt
