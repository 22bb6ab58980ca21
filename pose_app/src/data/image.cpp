// PNG reading and writing with libpng. libpng reports errors through longjmp; the functions that call it keep no
// C++ objects with destructors alive across setjmp, and turn failures into DataError afterwards.

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "data/file_bytes.hpp"
#include "pose/error.hpp"
#include "pose/image.hpp"

namespace pose {
namespace {

struct ReadState {
  const unsigned char* data;
  std::size_t size;
  std::size_t pos;
  char message[256];
};

void on_error(png_structp png, png_const_charp msg) {
  auto* st = static_cast<ReadState*>(png_get_error_ptr(png));
  std::snprintf(st->message, sizeof st->message, "%s", msg);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}
void on_read(png_structp png, png_bytep out, png_size_t n) {
  auto* st = static_cast<ReadState*>(png_get_io_ptr(png));
  if (st->pos + n > st->size) png_error(png, "truncated PNG data");
  std::memcpy(out, st->data + st->pos, n);
  st->pos += n;
}

struct Decoded {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0, channels = 0;
  std::vector<unsigned char> rows;  ///< height * rowbytes
  std::size_t rowbytes = 0;
};

// Decodes into `out` (allocated before setjmp, filled through raw pointers). Returns false with st.message set.
bool decode(ReadState& st, Decoded& out, bool want_rgb8) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &st, on_error, on_warning);
  if (png == nullptr) {
    std::snprintf(st.message, sizeof st.message, "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    std::snprintf(st.message, sizeof st.message, "out of memory");
    return false;
  }
  std::vector<png_bytep>* row_ptrs = new std::vector<png_bytep>();  // freed on both paths below
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    delete row_ptrs;
    return false;
  }
  png_set_read_fn(png, &st, on_read);
  png_set_user_limits(png, 20000, 20000);
  png_read_info(png, info);
  out.width = png_get_image_width(png, info);
  out.height = png_get_image_height(png, info);
  out.bit_depth = png_get_bit_depth(png, info);
  out.color_type = png_get_color_type(png, info);
  if (want_rgb8) {
    if (out.bit_depth == 16) png_set_strip_16(png);
    if (out.color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (out.color_type == PNG_COLOR_TYPE_GRAY || out.color_type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
    if (out.bit_depth < 8) png_set_expand(png);
    if (out.color_type & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_strip_alpha(png);
  } else {
    if (out.bit_depth != 16 || out.color_type != PNG_COLOR_TYPE_GRAY) {
      std::snprintf(st.message, sizeof st.message,
                    "expected a 16-bit single-channel depth PNG, got bit depth %d, colour type %d", out.bit_depth,
                    out.color_type);
      png_destroy_read_struct(&png, &info, nullptr);
      delete row_ptrs;
      return false;
    }
    const unsigned one = 1;
    unsigned char first;
    std::memcpy(&first, &one, 1);
    if (first == 1) png_set_swap(png);  // PNG stores 16-bit big-endian
  }
  png_read_update_info(png, info);
  out.rowbytes = png_get_rowbytes(png, info);
  out.channels = png_get_channels(png, info);
  out.rows.resize(out.rowbytes * out.height);
  row_ptrs->resize(out.height);
  for (png_uint_32 y = 0; y < out.height; ++y) (*row_ptrs)[y] = out.rows.data() + y * out.rowbytes;
  png_read_image(png, row_ptrs->data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  delete row_ptrs;
  return true;
}

Decoded decode_file(const std::string& path, bool want_rgb8) {
  const std::string bytes = detail::read_file_bytes(path);
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0)
    throw DataError(path, "not a PNG file (bad signature)");
  ReadState st{reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), 0, {0}};
  Decoded out;
  if (!decode(st, out, want_rgb8)) throw DataError(path, std::string("PNG error: ") + st.message);
  return out;
}

struct WriteState {
  char message[256];
};
void on_write_error(png_structp png, png_const_charp msg) {
  auto* st = static_cast<WriteState*>(png_get_error_ptr(png));
  std::snprintf(st->message, sizeof st->message, "%s", msg);
  png_longjmp(png, 1);
}

bool encode(FILE* f, WriteState& st, int width, int height, int bit_depth, int color_type, unsigned char** rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, on_write_error, on_warning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  // zlib's fastest level: synthesising training scenes spent most of its time in the default level's search, for
  // files about a fifth larger.
  png_set_compression_level(png, 1);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth, color_type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16) {
    const unsigned one = 1;
    unsigned char first;
    std::memcpy(&first, &one, 1);
    if (first == 1) png_set_swap(png);
  }
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

void write_png(const std::string& path, int width, int height, int bit_depth, int color_type, unsigned char* data,
               std::size_t rowbytes) {
  std::vector<unsigned char*> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) rows[static_cast<std::size_t>(y)] = data + static_cast<std::size_t>(y) * rowbytes;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw DataError(path, std::string("cannot open for writing: ") + std::strerror(errno));
  WriteState st{{0}};
  const bool ok = encode(f, st, width, height, bit_depth, color_type, rows.data());
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw DataError(path, std::string("PNG write error: ") + st.message);
}

}  // namespace

DepthImage read_depth_png(const std::string& path) {
  Decoded d = decode_file(path, false);
  DepthImage img;
  img.width = static_cast<int>(d.width);
  img.height = static_cast<int>(d.height);
  img.pixels.resize(static_cast<std::size_t>(d.width) * d.height);
  for (png_uint_32 y = 0; y < d.height; ++y)
    std::memcpy(img.pixels.data() + static_cast<std::size_t>(y) * d.width, d.rows.data() + y * d.rowbytes, d.width * 2);
  return img;
}

RgbImage read_rgb_png(const std::string& path) {
  Decoded d = decode_file(path, true);
  if (d.channels != 3) throw DataError(path, "could not convert the PNG to 8-bit RGB");
  RgbImage img;
  img.width = static_cast<int>(d.width);
  img.height = static_cast<int>(d.height);
  img.pixels.resize(static_cast<std::size_t>(d.width) * d.height);
  for (png_uint_32 y = 0; y < d.height; ++y)
    for (png_uint_32 x = 0; x < d.width; ++x) {
      const unsigned char* p = d.rows.data() + y * d.rowbytes + 3 * x;
      img.pixels[static_cast<std::size_t>(y) * d.width + x] = Rgb{p[0], p[1], p[2]};
    }
  return img;
}

void write_rgb_png(const std::string& path, const RgbImage& image) {
  std::vector<unsigned char> data(image.pixels.size() * 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    data[3 * i] = image.pixels[i].r;
    data[3 * i + 1] = image.pixels[i].g;
    data[3 * i + 2] = image.pixels[i].b;
  }
  write_png(path, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, data.data(), static_cast<std::size_t>(image.width) * 3);
}

void write_depth_png(const std::string& path, const DepthImage& image) {
  std::vector<std::uint16_t> data(image.pixels);
  write_png(path, image.width, image.height, 16, PNG_COLOR_TYPE_GRAY, reinterpret_cast<unsigned char*>(data.data()),
            static_cast<std::size_t>(image.width) * 2);
}

}  // namespace pose
