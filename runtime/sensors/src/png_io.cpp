#include "pointact/sensors/png_io.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <memory>
#include <vector>

#include "pointact/core/durable_file.h"

namespace pointact::sensors {

namespace {

struct File {
  std::FILE* f = nullptr;
  ~File() {
    if (f != nullptr) std::fclose(f);
  }
};

struct ErrorState {
  std::string message;
};

void on_error(png_structp png, png_const_charp msg) {
  auto* st = static_cast<ErrorState*>(png_get_error_ptr(png));
  st->message = msg;
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

// Reads header then rows; `want_depth` selects z16 (true) or RGB8 (false). info-only when rows == nullptr.
std::string read_png(const std::string& path, PngInfo* info, int want_w, int want_h, bool want_depth, void* out) {
  File file;
  file.f = std::fopen(path.c_str(), "rb");
  if (file.f == nullptr) return path + ": cannot open";
  unsigned char sig[8];
  if (std::fread(sig, 1, 8, file.f) != 8 || png_sig_cmp(sig, 0, 8) != 0) return path + ": not a PNG file";
  ErrorState st;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &st, on_error, on_warning);
  if (png == nullptr) return path + ": out of memory";
  png_infop pi = png_create_info_struct(png);
  std::vector<png_bytep> rows;
  PngInfo h;
  std::string err;  // declared before setjmp: nothing with a destructor is constructed after it
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &pi, nullptr);
    return path + ": malformed PNG (" + st.message + ")";
  }
  png_init_io(png, file.f);
  png_set_sig_bytes(png, 8);
  png_read_info(png, pi);
  h.width = static_cast<int>(png_get_image_width(png, pi));
  h.height = static_cast<int>(png_get_image_height(png, pi));
  h.bit_depth = png_get_bit_depth(png, pi);
  const int ct = png_get_color_type(png, pi);
  h.channels = png_get_channels(png, pi);
  if (info != nullptr) *info = h;
  if (out != nullptr) {
    if (h.width != want_w || h.height != want_h) {
      err = path + ": image is " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", expected " +
            std::to_string(want_w) + "x" + std::to_string(want_h);
    } else if (want_depth && (h.bit_depth != 16 || ct != PNG_COLOR_TYPE_GRAY)) {
      err = path + ": depth must be a 16-bit single-channel PNG (z16), found " + std::to_string(h.bit_depth) +
            "-bit with " + std::to_string(h.channels) + " channel(s)";
    } else if (!want_depth && h.bit_depth != 8) {
      err = path + ": color must be an 8-bit PNG, found " + std::to_string(h.bit_depth) + "-bit";
    } else {
      if (want_depth) {
        png_set_swap(png);  // PNG stores 16-bit samples big-endian
      } else {
        if (ct == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
        if (ct == PNG_COLOR_TYPE_GRAY || ct == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
        if ((ct & PNG_COLOR_MASK_ALPHA) != 0) png_set_strip_alpha(png);
      }
      png_read_update_info(png, pi);
      const std::size_t row_bytes =
          want_depth ? static_cast<std::size_t>(want_w) * 2 : static_cast<std::size_t>(want_w) * 3;
      if (png_get_rowbytes(png, pi) != row_bytes) {
        err = path + ": unexpected row size after conversion";
      } else {
        rows.resize(static_cast<std::size_t>(want_h));
        for (int y = 0; y < want_h; ++y)
          rows[static_cast<std::size_t>(y)] = static_cast<png_bytep>(out) + y * row_bytes;
        png_read_image(png, rows.data());
        png_read_end(png, nullptr);
      }
    }
  }
  png_destroy_read_struct(&png, &pi, nullptr);
  return err;
}

void append_to_buffer(png_structp png, png_bytep bytes, png_size_t n) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  try {
    out->append(reinterpret_cast<const char*>(bytes), n);
  } catch (...) {  // no C++ exception may cross libpng's C frames
    png_error(png, "out of memory");
  }
}
void no_flush(png_structp) {}

// Encoded in memory, then saved durably (core/durable_file.h): every write error reaches the caller and
// an interrupted save never leaves a truncated PNG under the final name.
std::string write_png(const std::string& path, int w, int h, bool depth, const void* data) {
  std::string encoded;
  ErrorState st;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, on_error, on_warning);
  if (png == nullptr) return path + ": out of memory";
  png_infop pi = png_create_info_struct(png);
  std::vector<png_bytep> rows(static_cast<std::size_t>(h));
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &pi);
    return path + ": writing failed (" + st.message + ")";
  }
  png_set_write_fn(png, &encoded, append_to_buffer, no_flush);
  png_set_compression_level(png, 1);  // depth frames compress well even at level 1; speed matters for the rig
  png_set_IHDR(png, pi, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), depth ? 16 : 8,
               depth ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, pi);
  if (depth) png_set_swap(png);
  const std::size_t row_bytes = static_cast<std::size_t>(w) * (depth ? 2 : 3);
  for (int y = 0; y < h; ++y) {
    rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(static_cast<const png_byte*>(data) + y * row_bytes);
  }
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &pi);
  if (const Status saved = core::write_file_durably(path, encoded); !saved.is_ok()) return saved.message();
  return "";
}

}  // namespace

namespace {
// libpng's error paths above build their message as text; callers get a Status.
Status as_status(const std::string& error) {
  return error.empty() ? Status::ok() : Status::error(StatusCode::kFormat, "%s", error.c_str());
}
}  // namespace

Status read_png_info(const std::string& path, PngInfo* info) {
  return as_status(read_png(path, info, 0, 0, false, nullptr));
}
Status read_png_z16(const std::string& path, int w, int h, std::uint16_t* depth) {
  return as_status(read_png(path, nullptr, w, h, true, depth));
}
Status read_png_rgb8(const std::string& path, int w, int h, std::uint8_t* rgb) {
  return as_status(read_png(path, nullptr, w, h, false, rgb));
}
Status write_png_z16(const std::string& path, int w, int h, const std::uint16_t* depth) {
  return as_status(write_png(path, w, h, true, depth));
}
Status write_png_rgb8(const std::string& path, int w, int h, const std::uint8_t* rgb) {
  return as_status(write_png(path, w, h, false, rgb));
}

}  // namespace pointact::sensors
