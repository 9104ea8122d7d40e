// Indexed-colour PNG writer with median-cut palette reduction (see render_png.hpp).
#include "render_png.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include <png.h>

namespace mrnav::render {

namespace {

struct Colour {
  std::uint32_t rgb;  ///< 0xRRGGBB
  std::uint64_t count;
  int ch(int c) const { return static_cast<int>((rgb >> (16 - 8 * c)) & 0xff); }
};

/// A set of colours of the histogram (a range of `colours`), split along its widest channel.
struct Bucket {
  std::size_t begin, end;
  int widest_range() const { return range; }
  int range = 0, channel = 0;
};

void measure(const std::vector<Colour>& cs, Bucket& b) {
  int lo[3] = {255, 255, 255}, hi[3] = {0, 0, 0};
  for (std::size_t i = b.begin; i < b.end; ++i)
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], cs[i].ch(c)), hi[c] = std::max(hi[c], cs[i].ch(c));
  b.range = -1;
  for (int c = 0; c < 3; ++c)
    if (hi[c] - lo[c] > b.range) b.range = hi[c] - lo[c], b.channel = c;
}

/// The palette: the most frequent colours exactly, then median cut of the others.
std::vector<std::uint32_t> make_palette(std::vector<Colour> cs) {
  std::vector<std::uint32_t> palette;
  if (cs.size() <= 256) {
    for (const Colour& c : cs) palette.push_back(c.rgb);
    return palette;
  }
  // Exact slots for the 96 most frequent colours (backgrounds, fills, robots, markers).
  std::stable_sort(cs.begin(), cs.end(), [](const Colour& a, const Colour& b) { return a.count > b.count; });
  const std::size_t exact = 96;
  for (std::size_t i = 0; i < exact; ++i) palette.push_back(cs[i].rgb);
  std::vector<Colour> rest(cs.begin() + exact, cs.end());
  std::sort(rest.begin(), rest.end(), [](const Colour& a, const Colour& b) { return a.rgb < b.rgb; });
  std::vector<Bucket> buckets{{0, rest.size()}};
  measure(rest, buckets[0]);
  while (buckets.size() < 256 - exact) {
    // Split the bucket with the widest channel range that has more than one colour.
    std::size_t pick = buckets.size();
    for (std::size_t i = 0; i < buckets.size(); ++i)
      if (buckets[i].end - buckets[i].begin > 1 &&
          (pick == buckets.size() || buckets[i].widest_range() > buckets[pick].widest_range()))
        pick = i;
    if (pick == buckets.size()) break;
    Bucket b = buckets[pick];
    const int ch = b.channel;
    std::sort(rest.begin() + static_cast<std::ptrdiff_t>(b.begin), rest.begin() + static_cast<std::ptrdiff_t>(b.end),
              [ch](const Colour& x, const Colour& y) { return x.ch(ch) != y.ch(ch) ? x.ch(ch) < y.ch(ch) : x.rgb < y.rgb; });
    std::uint64_t total = 0, acc = 0;
    for (std::size_t i = b.begin; i < b.end; ++i) total += rest[i].count;
    std::size_t mid = b.begin + 1;
    for (std::size_t i = b.begin; i + 1 < b.end; ++i) {
      acc += rest[i].count;
      mid = i + 1;
      if (2 * acc >= total) break;
    }
    Bucket lo{b.begin, mid}, hi{mid, b.end};
    measure(rest, lo);
    measure(rest, hi);
    buckets[pick] = lo;
    buckets.push_back(hi);
  }
  for (const Bucket& b : buckets) {
    double sum[3] = {0, 0, 0}, n = 0;
    for (std::size_t i = b.begin; i < b.end; ++i) {
      for (int c = 0; c < 3; ++c) sum[c] += static_cast<double>(rest[i].ch(c)) * static_cast<double>(rest[i].count);
      n += static_cast<double>(rest[i].count);
    }
    std::uint32_t rgb = 0;
    for (int c = 0; c < 3; ++c)
      rgb |= static_cast<std::uint32_t>(std::clamp(static_cast<int>(sum[c] / n + 0.5), 0, 255)) << (16 - 8 * c);
    palette.push_back(rgb);
  }
  return palette;
}

int nearest(const std::vector<std::uint32_t>& palette, std::uint32_t rgb) {
  int best = 0;
  long best_d = -1;
  const long r = (rgb >> 16) & 0xff, g = (rgb >> 8) & 0xff, b = rgb & 0xff;
  for (std::size_t i = 0; i < palette.size(); ++i) {
    const long dr = r - static_cast<long>((palette[i] >> 16) & 0xff), dg = g - static_cast<long>((palette[i] >> 8) & 0xff),
               db = b - static_cast<long>(palette[i] & 0xff);
    const long d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
    if (best_d < 0 || d < best_d) best_d = d, best = static_cast<int>(i);
    if (d == 0) break;
  }
  return best;
}

/// libpng's part: no C++ object lives between its setjmp and a longjmp into it.
bool write_indexed(std::FILE* f, int w, int h, const std::vector<png_color>& pal,
                   const std::vector<unsigned char>& rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  png_set_compression_level(png, 9);
  png_set_filter(png, 0, PNG_FILTER_NONE);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8, PNG_COLOR_TYPE_PALETTE,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_PLTE(png, info, pal.data(), static_cast<int>(pal.size()));
  png_write_info(png, info);
  for (int y = 0; y < h; ++y)
    png_write_row(png, rows.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

void write_png_palette(cairo_surface_t* s, const std::string& path) {
  cairo_surface_flush(s);
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  if (!data || w <= 0 || h <= 0) throw std::runtime_error("cannot write " + path + ": empty image");
  auto pixel = [&](int x, int y) {
    std::uint32_t v;
    std::copy_n(data + static_cast<std::ptrdiff_t>(y) * stride + 4 * x, 4, reinterpret_cast<unsigned char*>(&v));
    return v & 0xffffffu;  // cairo stores 0xAARRGGBB in native byte order
  };

  std::unordered_map<std::uint32_t, std::uint64_t> histogram;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ++histogram[pixel(x, y)];
  std::vector<Colour> colours;
  colours.reserve(histogram.size());
  for (const auto& [rgb, n] : histogram) colours.push_back({rgb, n});
  std::sort(colours.begin(), colours.end(), [](const Colour& a, const Colour& b) { return a.rgb < b.rgb; });
  const std::vector<std::uint32_t> palette = make_palette(colours);
  std::unordered_map<std::uint32_t, unsigned char> index;
  index.reserve(colours.size());
  for (const Colour& c : colours) index[c.rgb] = static_cast<unsigned char>(nearest(palette, c.rgb));

  std::vector<png_color> pal(palette.size());
  for (std::size_t i = 0; i < palette.size(); ++i)
    pal[i] = {static_cast<png_byte>(palette[i] >> 16), static_cast<png_byte>(palette[i] >> 8),
              static_cast<png_byte>(palette[i])};
  std::vector<unsigned char> rows(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      rows[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] = index[pixel(x, y)];

  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  const bool ok = write_indexed(f, w, h, pal, rows);
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error("cannot write " + path + (ok ? "" : ": libpng error"));
}

}  // namespace mrnav::render
