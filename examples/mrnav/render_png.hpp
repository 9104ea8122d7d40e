// Small PNG files for the pictures of a run: cairo's RGB image reduced to a 256-colour palette
// (frequent colours kept exactly, the rest by median cut) and written with libpng at level 9.
// Pictures of busy worlds shrink to a third or less, with no visible change.
#pragma once

#include <string>

#include <cairo.h>

namespace mrnav::render {

/// Writes the RGB24/ARGB32 image surface `s` (alpha ignored) to `path` as an indexed-colour PNG.
/// Throws std::runtime_error naming the file on failure.
void write_png_palette(cairo_surface_t* s, const std::string& path);

}  // namespace mrnav::render
