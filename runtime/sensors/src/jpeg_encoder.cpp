#include "pointact/sensors/jpeg_encoder.h"

#include <csetjmp>
#include <cstdio>

// jpeglib.h needs FILE and size_t declared first.
#include <jerror.h>
#include <jpeglib.h>

namespace pointact::sensors {

namespace {

struct ErrorMgr {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void on_error(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<ErrorMgr*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}

struct FixedDest {
  jpeg_destination_mgr pub;
  bool overflow;
};

void init_dest(j_compress_ptr) {}
boolean empty_output(j_compress_ptr cinfo) {
  // The whole buffer is full and libjpeg wants more: the frame does not fit the fixed capacity.
  reinterpret_cast<FixedDest*>(cinfo->dest)->overflow = true;
  ERREXIT(cinfo, JERR_BUFFER_SIZE);
  return TRUE;
}
void term_dest(j_compress_ptr) {}

}  // namespace

Status encode_jpeg(const std::uint8_t* rgb, int width, int height, int quality, std::uint8_t* out, std::size_t capacity,
                   std::size_t* written) {
  *written = 0;
  jpeg_compress_struct cinfo;
  ErrorMgr err;
  FixedDest dest;
  dest.overflow = false;
  cinfo.err = jpeg_std_error(&err.pub);
  err.pub.error_exit = on_error;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&cinfo);
    if (dest.overflow)
      return Status::error(StatusCode::kInvalidArgument, "JPEG larger than the %zu-byte buffer", capacity);
    return Status::error(StatusCode::kInternal, "libjpeg: %s", err.message);
  }
  jpeg_create_compress(&cinfo);
  dest.pub.next_output_byte = out;
  dest.pub.free_in_buffer = capacity;
  dest.pub.init_destination = init_dest;
  dest.pub.empty_output_buffer = empty_output;
  dest.pub.term_destination = term_dest;
  cinfo.dest = &dest.pub;
  cinfo.image_width = static_cast<JDIMENSION>(width);
  cinfo.image_height = static_cast<JDIMENSION>(height);
  cinfo.input_components = 3;
  cinfo.in_color_space = JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(rgb + static_cast<std::size_t>(cinfo.next_scanline) * width * 3);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  *written = capacity - dest.pub.free_in_buffer;
  jpeg_destroy_compress(&cinfo);
  return Status::ok();
}

}  // namespace pointact::sensors
