// Shading and styles shared by every scene renderer (DESIGN.md section 8; paper figure 3).
//
// Lighting of a hit with unit normal n (facing the camera), from a key light in direction L
// (unit, toward the light) and a sky/ground ambient:
//   light = clamp(key_intensity * max(0, n . L) * shadow
//                 + ao * mix(ground_ambient, sky_ambient, (1 + n . up) / 2), 0, 1)
// where shadow in [0, 1] is the key light's visibility and ao in [0, 1] the ambient occlusion;
// each renderer estimates them its own way (documented where it does), so renderers agree on the
// lighting exactly where shadow and ao are 1 and only approximately elsewhere. Depth and normals
// are what the cross-checks compare.
//
// Styles turn RenderBuffers into an image:
//   kShaded  albedo * light over a vertical sky gradient background;
//   kPen     pen and ink (G. Winkenbach and D. H. Salesin, "Computer-generated pen-and-ink
//            illustration", SIGGRAPH 1994): white paper, black outlines where the instance
//            changes, where depth jumps relative to the distance, and where neighbouring normals
//            differ by more than a crease angle; hatching strokes in screen space whose density
//            follows the tone (1 - light), a second direction crossing the first in the darkest
//            tones.
//
// Details of composeImage (8-bit RGB, display values, no gamma; pixel (x, y) of the image is
// pixel (x, y) of the buffers):
//   kShaded  a hit pixel is round(255 * clamp(albedo * light, 0, 1)); a miss shows the sky,
//            mix(kSkyTop, kSkyBottom, (y + 0.5) / height).
//   kPen     two 4-neighbours p, q form an edge when exactly one of them is a miss, or they hit
//            different instances, or their depths jump (an outline), or the angle between their
//            normals exceeds crease_degrees (a crease). Depths jump where
//            |depth_p - depth_q| > depth_jump * min(depth_p, depth_q); given the camera the
//            buffers were rendered with, only where moreover neither pixel lies on the other's
//            tangent plane: with r the primary ray directions (camera.h) and n the normals,
//            q's depth predicted from p's plane is depth_p (n_p . r_p) / (n_p . r_q) (no
//            prediction where |n_p . r_q| < 1e-3), and the jump counts when both predictions
//            (p from q's plane too) miss by more than depth_jump * min(depth_p, depth_q). A
//            steep face seen at a grazing angle then gets no outline across it, an occluding
//            edge still does.
//            an edge inks the nearer pixel of the two (smaller depth; the first in row-major
//            order on a tie), black (kInk), so lines are one pixel wide and lie on the
//            occluding surface. Other hit pixels get hatching with tone = 1 - light and
//            s = hatch_spacing: strokes along x + y = c (mod s) at c = 0 where tone > 0.3 and
//            also at c = s / 2 where tone > 0.5, crossed by strokes along x - y = c (mod s) at
//            c = 0 where tone > 0.7 and c = s / 2 where tone > 0.85, drawn kHatchInk; all
//            else, and every miss, is white paper (255).
// Both styles are pure functions of the buffers and the options (no randomness, no threads).
#pragma once

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/render/camera.h"
#include "coab/render/contact_sheet.h"

namespace coab::render {

enum class Style { kShaded = 0, kPen = 1 };

struct ShadingOptions {
  glm::dvec3 key_light{0.4, 1.0, 0.6};    // toward the light (normalized on use); non-zero
  double key_intensity = 0.7;             // [0, 4]
  double sky_ambient = 0.45;              // [0, 4]
  double ground_ambient = 0.2;            // [0, 4]
  glm::dvec3 up{0.0, 1.0, 0.0};           // world up (unit on use)
  glm::vec3 albedo{0.80f, 0.62f, 0.45f};  // kShaded surface colour, [0, 1]
  double crease_degrees = 40.0;           // kPen crease lines; (0, 180)
  double depth_jump = 0.02;               // kPen outline where |dz| > depth_jump * depth; (0, 1]
  int hatch_spacing = 6;                  // kPen pixels between hatching strokes; [2, 64]
};

inline const glm::vec3 kSkyTop{0.60f, 0.72f, 0.88f};             // kShaded background, top row
inline const glm::vec3 kSkyBottom{0.93f, 0.94f, 0.96f};          // kShaded background, bottom row
inline constexpr unsigned char kInk = 0;                         // kPen outlines and creases
inline constexpr unsigned char kHatchInk = 70;                   // kPen hatching strokes
inline constexpr double kHatchTones[4] = {0.3, 0.5, 0.7, 0.85};  // kPen stroke thresholds

// Ok when the options are in the ranges stated beside them (finite; key_light and up non-zero).
// Errors: kInvalidArgument naming the field.
Status validateShadingOptions(const ShadingOptions& options);

// The lighting formula above (options assumed valid; key_light and up are normalized here).
double lightAt(const glm::dvec3& normal, double shadow, double ao, const ShadingOptions& options);

// The image of `buffers` in `style`; `camera` (may be null) is the camera the buffers were
// rendered with, for kPen's depth-jump test (above). Errors: kInvalidArgument (buffers of
// inconsistent sizes, options out of range, an invalid camera).
Result<Image> composeImage(const RenderBuffers& buffers, Style style,
                           const ShadingOptions& options = {}, const Camera* camera = nullptr);

}  // namespace coab::render
