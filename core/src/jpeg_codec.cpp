// JPEG through libjpeg(-turbo): 8-bit gray or RGB. libjpeg reports errors by calling error_exit,
// which must not return: it longjmps back to a function holding only trivially destructible
// locals, so the jump skips no destructor.

#include <cstdio>  // jpeglib.h needs FILE
// clang-format off
#include <jpeglib.h>
#include <jerror.h>  // ERREXIT, for the sink's out-of-memory
// clang-format on

#include <csetjmp>
#include <cstdlib>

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

// The compressed bytes, in a buffer this code owns. libjpeg's jpeg_mem_dest frees its first
// buffer when it grows and tells the caller the new one only when the image is finished, so an
// error after a growth (out of memory) left the caller a freed pointer to free again.
struct JpegSink {
  jpeg_destination_mgr manager{};  // first, so libjpeg's pointer is ours
  unsigned char* data = nullptr;   // malloc'd; freed by the owner whatever happens
  std::size_t capacity = 0, size = 0;
};

JpegSink& sink_of(j_compress_ptr info) {
  return *reinterpret_cast<JpegSink*>(info->dest);
}

void sink_init(j_compress_ptr info) {
  JpegSink& sink = sink_of(info);
  constexpr std::size_t kFirst = std::size_t{64} << 10;
  sink.data = static_cast<unsigned char*>(std::malloc(kFirst));
  if (!sink.data) ERREXIT1(info, JERR_OUT_OF_MEMORY, 10);
  sink.capacity = kFirst;
  sink.manager.next_output_byte = sink.data;
  sink.manager.free_in_buffer = kFirst;
}

// Called when the buffer is full: it doubles, keeping what is written. A failed realloc leaves
// the old buffer, still the sink's, to its owner.
boolean sink_grow(j_compress_ptr info) {
  JpegSink& sink = sink_of(info);
  auto* grown = static_cast<unsigned char*>(std::realloc(sink.data, 2 * sink.capacity));
  if (!grown) ERREXIT1(info, JERR_OUT_OF_MEMORY, 10);
  sink.data = grown;
  sink.manager.next_output_byte = grown + sink.capacity;
  sink.manager.free_in_buffer = sink.capacity;
  sink.capacity *= 2;
  return TRUE;
}

void sink_term(j_compress_ptr info) {
  JpegSink& sink = sink_of(info);
  sink.size = sink.capacity - sink.manager.free_in_buffer;
}

bool compress(jpeg_compress_struct& info, JpegErrors& errors, const Image& image, JpegSink& sink) {
  if (setjmp(errors.jump)) return false;
  jpeg_create_compress(&info);
  sink.manager.init_destination = sink_init;
  sink.manager.empty_output_buffer = sink_grow;
  sink.manager.term_destination = sink_term;
  info.dest = &sink.manager;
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
  JpegSink sink;
  const bool ok = compress(info, errors, image, sink);
  jpeg_destroy_compress(&info);  // leaves info.dest, the sink, alone
  std::vector<unsigned char> out;
  try {
    if (ok) out.assign(sink.data, sink.data + sink.size);
  } catch (...) {
    std::free(sink.data);
    throw;
  }
  std::free(sink.data);
  if (!ok) throw UserError(std::string("cannot encode JPEG: ") + errors.message, name);
  return out;
}

}  // namespace chutelab::codecs
