// JPEG through libjpeg(-turbo): 8-bit gray or RGB. libjpeg reports errors by calling error_exit,
// which must not return: it longjmps back to a function holding only trivially destructible
// locals, so the jump skips no destructor.

#include <cstdio>  // jpeglib.h needs FILE
// clang-format off
#include <jpeglib.h>
// clang-format on

#include <csetjmp>

#include "image_codecs.hpp"

namespace chutelab::codecs {
namespace {

struct JpegErrors {
  jpeg_error_mgr manager;  // first, so libjpeg's pointer is ours
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void on_jpeg_error(j_common_ptr info) {
  auto* errors = reinterpret_cast<JpegErrors*>(info->err);
  (*info->err->format_message)(info, errors->message);
  std::longjmp(errors->jump, 1);
}

// Level −1 is a warning about corrupt data ("premature end of JPEG file"), which libjpeg would
// paper over with gray rows: refused, like any other damage. Levels ≥ 0 are trace messages.
void on_jpeg_message(j_common_ptr info, int level) {
  if (level < 0) on_jpeg_error(info);
}

void init_errors(JpegErrors& errors) {
  jpeg_std_error(&errors.manager);
  errors.manager.error_exit = on_jpeg_error;
  errors.manager.emit_message = on_jpeg_message;
  errors.message[0] = '\0';
}

struct JpegShape {
  int width = 0, height = 0, channels = 0;
};

bool read_jpeg_header(jpeg_decompress_struct& info, JpegErrors& errors,
                      std::span<const unsigned char> bytes, JpegShape& shape) {
  if (setjmp(errors.jump)) return false;
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&info, TRUE);
  if (info.num_components != 1 && info.num_components != 3) {
    std::snprintf(errors.message, sizeof errors.message,
                  "%d colour components (gray and RGB are read)", info.num_components);
    return false;
  }
  info.out_color_space = info.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  shape = {static_cast<int>(info.image_width), static_cast<int>(info.image_height),
           info.num_components};
  return true;
}

bool begin_scanlines(jpeg_decompress_struct& info, JpegErrors& errors, JpegShape& shape) {
  if (setjmp(errors.jump)) return false;
  jpeg_start_decompress(&info);
  shape = {static_cast<int>(info.output_width), static_cast<int>(info.output_height),
           info.output_components};
  return true;
}

bool read_scanlines(jpeg_decompress_struct& info, JpegErrors& errors, std::byte* out,
                    std::size_t stride) {
  if (setjmp(errors.jump)) return false;
  while (info.output_scanline < info.output_height) {
    JSAMPROW row = reinterpret_cast<JSAMPROW>(out + info.output_scanline * stride);
    jpeg_read_scanlines(&info, &row, 1);
  }
  jpeg_finish_decompress(&info);
  return true;
}

bool compress(jpeg_compress_struct& info, JpegErrors& errors, const Image& image,
              unsigned char** out, unsigned long* size) {
  if (setjmp(errors.jump)) return false;
  jpeg_create_compress(&info);
  jpeg_mem_dest(&info, out, size);
  info.image_width = static_cast<JDIMENSION>(image.width());
  info.image_height = static_cast<JDIMENSION>(image.height());
  info.input_components = image.channels();
  info.in_color_space = image.channels() == 3 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&info);
  jpeg_set_quality(&info, 95, TRUE);  // the quality OpenCV and most tools default to
  jpeg_start_compress(&info, TRUE);
  const std::size_t stride = image.bytes().size() / static_cast<std::size_t>(image.height());
  while (info.next_scanline < info.image_height) {
    // jpeg_write_scanlines takes non-const rows but only reads them.
    JSAMPROW row = const_cast<JSAMPROW>(
        reinterpret_cast<const JSAMPLE*>(image.bytes().data() + info.next_scanline * stride));
    jpeg_write_scanlines(&info, &row, 1);
  }
  jpeg_finish_compress(&info);
  return true;
}

// Destroyed however decode_jpeg leaves; jpeg_destroy is safe on a struct never created.
struct JpegReader {
  jpeg_decompress_struct info{};
  ~JpegReader() { jpeg_destroy_decompress(&info); }
};

}  // namespace

Image decode_jpeg(std::span<const unsigned char> bytes, const std::string& name) {
  if (bytes.size() < 3 || bytes[0] != 0xff || bytes[1] != 0xd8) {
    throw UserError("not a JPEG file (no JPEG signature)", name);
  }
  JpegReader r;
  JpegErrors errors{};
  init_errors(errors);
  r.info.err = &errors.manager;
  JpegShape shape;
  const auto fail = [&] {
    return UserError(std::string("unreadable JPEG: ") + errors.message, name);
  };
  if (!read_jpeg_header(r.info, errors, bytes, shape)) throw fail();
  require_plausible_size(shape.width, shape.height, shape.channels,
                         static_cast<double>(bytes.size()), 1100.0, "JPEG", name);
  if (!begin_scanlines(r.info, errors, shape)) throw fail();
  Image image(shape.width, shape.height, shape.channels, PixelType::u8);
  const std::size_t stride = image.bytes().size() / static_cast<std::size_t>(shape.height);
  if (!read_scanlines(r.info, errors, image.bytes().data(), stride)) throw fail();
  return image;
}

std::vector<unsigned char> encode_jpeg(const Image& image, const std::string& name) {
  if (image.type() != PixelType::u8) {
    throw UserError("JPEG holds 8-bit samples; write 16-bit or float images as .png or .tif", name);
  }
  if (image.empty()) throw UserError("refusing to write an empty image", name);
  jpeg_compress_struct info{};
  JpegErrors errors{};
  init_errors(errors);
  info.err = &errors.manager;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  const bool ok = compress(info, errors, image, &buffer, &size);
  jpeg_destroy_compress(&info);
  std::vector<unsigned char> out;
  if (ok) out.assign(buffer, buffer + size);
  std::free(buffer);  // jpeg_mem_dest allocates with malloc
  if (!ok) throw UserError(std::string("cannot encode JPEG: ") + errors.message, name);
  return out;
}

}  // namespace chutelab::codecs
