// Contact sheets: a grid of small CPU renderings of meshes (the levels of a spectrum side by
// side, or originals beside their abstractions), written as PNG, so a person can look at what the
// engine made. A software rasterizer: no GPU, no window. Not part of the paper's method; it only
// shows its results (the paper's figures are such sheets, e.g. its Figure 1).
//
// Every panel is drawn with one shared camera (a perspective three-quarter view from the
// front-right and above whose field of view fits the bounding sphere of the union of all panels'
// vertices), so panels at the same scale are comparable: depth-buffered triangles, Lambert shading
// with a key light plus a sky/ground hemisphere ambient, smooth normals within a crease angle,
// dark outlines where depth jumps (silhouettes) and lighter lines where the normal jumps (creases),
// supersampled for anti-aliasing. Each panel has a caption under it (stb_easy_font).
//
// Layout, in pixels, with gap g = kSheetGap:
//   width  = columns * (panel_width + g) + g
//   height = title_band + g + rows * (panel_height + caption_band + g)
// where rows = ceil(panels / columns), caption_band = captionBandHeight(options) and title_band =
// titleBandHeight(options) (0 without a title). Panel i sits in row i / columns, column
// i % columns; a one-pixel frame is drawn just outside each panel's rectangle (inside the gap).
// contactSheetLayout() returns all rectangles.
//
// Output depends only on the panels and the options (not on `threads`): same inputs, same bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"

namespace coab::render {

struct SheetPanel {
  std::vector<glm::vec3> positions;   // any units; all panels of one sheet share them; finite
  std::vector<glm::uvec3> triangles;  // indices into positions; either winding (two-sided)
  std::string caption;  // printable ASCII (others are drawn as '?'); cut to fit with "..."
  glm::vec3 color{0.80f, 0.62f, 0.45f};  // albedo in [0, 1] (clamped), display (sRGB) values
  // Empty, or one albedo per triangle (overrides `color`), e.g. one colour per primitive.
  std::vector<glm::vec3> triangle_colors;
};

struct ContactSheetOptions {
  int panel_width = 256;       // pixels; in [32, 4096]
  int panel_height = 256;      // pixels; in [32, 4096]
  int columns = 0;             // 0: ceil(sqrt(panel count)); else in [1, 1024]
  bool shared_framing = true;  // false: each panel framed on its own bounds
  std::string title;           // drawn above the grid when not empty (cut to fit)

  // View. The models' frame: `up` (glTF: +Y) and `front`, the direction the models face (glTF:
  // +Z); right = up x front. Both finite and non-zero, not parallel (front is made orthogonal to
  // up). The camera looks at the bounding sphere's centre from the direction
  // cos(el) (cos(az) front + sin(az) right) + sin(el) up.
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  glm::vec3 front{0.0f, 0.0f, 1.0f};
  float azimuth_degrees = 35.0f;        // from the front toward the right; in [-180, 180]
  float elevation_degrees = 25.0f;      // above the horizontal; in [-89, 89]
  float field_of_view_degrees = 30.0f;  // across the panel's shorter side; in [5, 120]

  // Shading: albedo * (key_intensity * max(0, n.L) + mix(ground, sky, (1 + n.up) / 2)), clamped
  // to [0, 1], with n the (two-sided) unit normal facing the camera and L the unit key light
  // direction. key_light is given in the (right, up, front) frame, toward the light; non-zero.
  glm::vec3 key_light{0.35f, 1.0f, 0.7f};
  float key_intensity = 0.65f;  // in [0, 4]
  float sky_ambient = 0.4f;     // ambient from +up; in [0, 4]
  float ground_ambient = 0.2f;  // ambient from -up; in [0, 4]
  // Normals are averaged over the triangles around a vertex whose normals are within this angle
  // of the corner's own triangle (0: flat shading); in [0, 180].
  float crease_angle_degrees = 40.0f;

  bool outlines = true;      // dark lines where the depth jumps and along the silhouette
  bool crease_lines = true;  // lighter lines where neighbouring normals differ by > crease angle

  float caption_scale = 0.0f;  // stb_easy_font scale; 0: clamp(floor(panel_width/80)/2, 1, 3);
                               // else in [0.5, 8]
  int supersample = 2;         // samples per pixel along each axis; in [1, 4]
  int threads = 0;             // worker threads (0: hardware concurrency); in [0, 256]
};

// An 8-bit RGB image, rows top to bottom.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3
};

// Fixed colours, as 8-bit grey levels (R = G = B).
inline constexpr std::uint8_t kSheetBackgroundGrey = 255;  // gaps, caption and title bands
inline constexpr std::uint8_t kPanelBackgroundGrey = 244;  // where no triangle covers a panel
inline constexpr std::uint8_t kFrameGrey = 180;            // the one-pixel frame around panels

inline constexpr int kSheetGap = 8;         // pixels between and around panels
inline constexpr double kFitMargin = 1.04;  // the framed sphere's radius is scaled by this

struct PixelRect {
  int x = 0;  // left column
  int y = 0;  // top row
  int width = 0;
  int height = 0;
};

struct SheetLayout {
  int width = 0;
  int height = 0;
  int columns = 0;
  int rows = 0;
  PixelRect title;                  // height 0 without a title
  std::vector<PixelRect> panels;    // the rendered area of each panel, in panel order
  std::vector<PixelRect> captions;  // the caption band under each panel
};

// Caption band height: ceil(12 * caption scale) + 4 (stb_easy_font lines are 12 units).
int captionBandHeight(const ContactSheetOptions& options);
// Title band height (0 without a title): ceil(12 * 1.5 * caption scale) + kSheetGap.
int titleBandHeight(const ContactSheetOptions& options);

// The sheet's geometry for `panel_count` panels. Errors: kInvalidArgument (options out of range,
// no panel, an image over 16384 x 16384 pixels).
Result<SheetLayout> contactSheetLayout(std::size_t panel_count, const ContactSheetOptions& options);

// Renders the sheet. Empty panels (no triangles) are drawn as a caption on the background.
// Errors: kInvalidArgument (options out of range, no panel, an index out of range, a non-finite
// position or colour, triangle_colors neither empty nor one per triangle, an image over
// 16384 x 16384 pixels); kLimitExceeded (out of memory).
Result<Image> renderContactSheet(std::span<const SheetPanel> panels,
                                 const ContactSheetOptions& options = {});

// PNG bytes of the image (stb_image_write, deterministic). Errors: kInvalidArgument (an empty or
// inconsistent image), kInternal (the encoder failed).
Result<std::string> encodePng(const Image& image);

// encodePng, written with coab::writeFileAtomic.
// Errors: those of encodePng, kIoError (prefixed with the path).
Status writePng(const std::filesystem::path& path, const Image& image);

}  // namespace coab::render
