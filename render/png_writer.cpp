#include "render/png_writer.h"

#include <fcntl.h>
#include <png.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace rt {
namespace {

// libpng reports errors by longjmp. The functions that call setjmp below hold only trivially
// destructible locals, so jumping out of libpng skips no destructor; the C++ side turns the
// error text into an exception afterwards.

struct ErrorText {
  char message[256] = {};
};

void OnError(png_structp png, png_const_charp message) {
  auto* text = static_cast<ErrorText*>(png_get_error_ptr(png));
  std::snprintf(text->message, sizeof text->message, "%s", message);
  png_longjmp(png, 1);
}

void OnWarning(png_structp, png_const_charp) {}

/// Encodes rows into an open file; false with `error` filled on failure.
bool Encode(FILE* file, int width, int height, png_const_bytep const* rows, ErrorText* error) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, error, OnError, OnWarning);
  if (png == nullptr) {
    std::snprintf(error->message, sizeof error->message, "png_create_write_struct failed");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    if (error->message[0] == '\0')
      std::snprintf(error->message, sizeof error->message, "png_create_info_struct failed");
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  png_write_image(png, const_cast<png_bytepp>(rows));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

/// Decodes a PNG into 8-bit RGBA; `pixels` must be sized by the caller after the header is
/// read, so this runs in two calls: with pixels == nullptr it only reads the size.
struct DecodeState {
  png_structp png = nullptr;
  png_infop info = nullptr;
  png_uint_32 width = 0, height = 0;
};

bool DecodeHeader(FILE* file, DecodeState* s, ErrorText* error) {
  s->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, error, OnError, OnWarning);
  if (s->png == nullptr) {
    std::snprintf(error->message, sizeof error->message, "png_create_read_struct failed");
    return false;
  }
  s->info = png_create_info_struct(s->png);
  if (s->info == nullptr || setjmp(png_jmpbuf(s->png))) {
    png_destroy_read_struct(&s->png, &s->info, nullptr);
    if (error->message[0] == '\0')
      std::snprintf(error->message, sizeof error->message, "png_create_info_struct failed");
    return false;
  }
  png_init_io(s->png, file);
  png_read_info(s->png, s->info);
  // whatever the file holds, deliver 8-bit RGBA
  png_set_expand(s->png);
  png_set_strip_16(s->png);
  png_set_gray_to_rgb(s->png);
  png_set_add_alpha(s->png, 0xff, PNG_FILLER_AFTER);
  png_set_interlace_handling(s->png);
  png_read_update_info(s->png, s->info);
  s->width = png_get_image_width(s->png, s->info);
  s->height = png_get_image_height(s->png, s->info);
  return true;
}

bool DecodeRows(DecodeState* s, png_bytepp rows, ErrorText* error) {
  if (setjmp(png_jmpbuf(s->png))) {
    png_destroy_read_struct(&s->png, &s->info, nullptr);
    (void)error;
    return false;
  }
  if (png_get_rowbytes(s->png, s->info) != static_cast<size_t>(s->width) * 4)
    png_error(s->png, "unexpected row size after conversion to RGBA");
  png_read_image(s->png, rows);
  png_read_end(s->png, nullptr);
  png_destroy_read_struct(&s->png, &s->info, nullptr);
  return true;
}

std::string Errno() { return std::strerror(errno); }

}  // namespace

void WritePng(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * image.height * 4)
    throw std::runtime_error("WritePng " + path + ": the image is empty or its size is wrong");
  // a unique temporary name next to the target, so that rename() is atomic
  static std::atomic<unsigned> counter{0};
  const std::string temp =
      path + ".tmp-" + std::to_string(getpid()) + "-" + std::to_string(counter.fetch_add(1));
  const int fd = open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0)
    throw std::runtime_error("WritePng " + path + ": cannot create " + temp + ": " + Errno());
  FILE* file = fdopen(fd, "wb");
  if (file == nullptr) {
    const std::string why = Errno();
    close(fd);
    unlink(temp.c_str());
    throw std::runtime_error("WritePng " + path + ": " + why);
  }
  std::vector<png_const_bytep> rows(image.height);
  for (int y = 0; y < image.height; ++y)
    rows[y] = image.rgba.data() + static_cast<size_t>(y) * image.width * 4;
  ErrorText error;
  const bool encoded = Encode(file, image.width, image.height, rows.data(), &error);
  const bool flushed = std::fflush(file) == 0;
  const std::string flush_error = flushed ? "" : Errno();
  const bool closed = std::fclose(file) == 0;
  if (!encoded || !flushed || !closed) {
    unlink(temp.c_str());
    throw std::runtime_error("WritePng " + path + ": " +
                             (!encoded ? std::string(error.message)
                                       : "write failed: " + (flushed ? Errno() : flush_error)));
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const std::string why = Errno();
    unlink(temp.c_str());
    throw std::runtime_error("WritePng " + path + ": cannot rename " + temp + ": " + why);
  }
}

std::string EncodePng(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * image.height * 4)
    throw std::runtime_error("EncodePng: the image is empty or its size is wrong");
  char* data = nullptr;
  size_t size = 0;
  FILE* file = open_memstream(&data, &size);
  if (file == nullptr) throw std::runtime_error("EncodePng: open_memstream: " + Errno());
  std::vector<png_const_bytep> rows(image.height);
  for (int y = 0; y < image.height; ++y)
    rows[y] = image.rgba.data() + static_cast<size_t>(y) * image.width * 4;
  ErrorText error;
  const bool encoded = Encode(file, image.width, image.height, rows.data(), &error);
  const bool closed = std::fclose(file) == 0;
  std::string bytes = encoded && closed && data ? std::string(data, size) : std::string();
  std::free(data);
  if (!encoded) throw std::runtime_error(std::string("EncodePng: ") + error.message);
  if (!closed) throw std::runtime_error("EncodePng: out of memory");
  return bytes;
}

Image ReadPng(const std::string& path) {
  FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) throw std::runtime_error("ReadPng " + path + ": " + Errno());
  unsigned char signature[8] = {};
  if (std::fread(signature, 1, 8, file) != 8 || png_sig_cmp(signature, 0, 8) != 0) {
    std::fclose(file);
    throw std::runtime_error("ReadPng " + path + ": not a PNG file");
  }
  std::rewind(file);
  ErrorText error;
  DecodeState state;
  if (!DecodeHeader(file, &state, &error)) {
    std::fclose(file);
    throw std::runtime_error("ReadPng " + path + ": " + error.message);
  }
  Image image(static_cast<int>(state.width), static_cast<int>(state.height));
  std::vector<png_bytep> rows(state.height);
  for (png_uint_32 y = 0; y < state.height; ++y)
    rows[y] = image.rgba.data() + static_cast<size_t>(y) * state.width * 4;
  const bool ok = DecodeRows(&state, rows.data(), &error);
  std::fclose(file);
  if (!ok) throw std::runtime_error("ReadPng " + path + ": " + error.message);
  return image;
}

}  // namespace rt
