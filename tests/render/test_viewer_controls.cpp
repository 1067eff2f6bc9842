// The viewer's controls (render/viewer_controls.h) without a window: camera moves by their
// formulas, levels, selection, styles, named views, and the script parser.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "coab/render/viewer_controls.h"
#include "render/raymarch_test_support.h"

namespace {

using namespace coab;
using render::ViewerAction;
using render::ViewerActionKind;
using render::ViewerState;

// A scene of two random spectra with 3 and 5 levels (their content does not matter to the
// controls), three instances, two named views.
implicit::Scene testScene() {
  implicit::Scene scene;
  implicit::testing::Rng rng(7);
  for (int levels : {3, 5}) {
    scene.spectra.push_back(implicit::testing::randomSpectrum(rng, levels, 1));
  }
  for (int i = 0; i < 3; ++i) {
    implicit::SceneInstance instance;
    instance.spectrum = i == 0 ? 0 : 1;
    instance.level = i + 1;
    instance.translation = glm::dvec3(1.5 * i, 0.0, 0.0);
    scene.instances.push_back(instance);
  }
  scene.views.push_back({"front", {0.0, 1.0, 5.0}, {0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 45.0});
  scene.views.push_back({"top", {0.0, 6.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, -1.0}, 30.0});
  return scene;
}

const mesh::Aabb kBounds{glm::dvec3(-0.5), glm::dvec3(3.5, 0.5, 0.5)};

ViewerState state(const std::string& view = "", render::LevelChoice levels = {}) {
  auto s = render::initialViewerState(testScene(), kBounds, 4.0 / 3.0, levels, view,
                                      render::Style::kShaded);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return s.ok() ? *s : ViewerState{};
}

ViewerAction act(ViewerActionKind kind, double a = 0.0, double b = 0.0, std::int64_t n = 0,
                 std::string text = "") {
  ViewerAction x;
  x.kind = kind;
  x.a = a;
  x.b = b;
  x.n = n;
  x.text = std::move(text);
  return x;
}

render::ViewerChange apply(ViewerState& s, const ViewerAction& a) {
  auto c = render::applyViewerAction(s, a, testScene().views);
  EXPECT_TRUE(c.ok()) << c.error().message;
  return c.ok() ? *c : render::ViewerChange{};
}

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// The first named view is the default start; "auto" is frameBounds' camera; levels follow
// resolveLevel (chosen: the instances' own 1, 2, 3; level 4 clamps to 3 on the 3-level model).
TEST(ViewerControls, InitialState) {
  ViewerState s = state();
  expectNear(s.camera.eye, {0.0, 1.0, 5.0});
  EXPECT_EQ(s.camera.fov_y_degrees, 45.0);
  EXPECT_EQ(s.view_index, 0);
  EXPECT_EQ(s.levels, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(s.level_counts, (std::vector<int>{3, 5, 5}));
  ViewerState a = state("auto", {false, 4});
  const render::Camera framed = render::frameBounds(kBounds, 4.0 / 3.0);
  expectNear(a.camera.eye, framed.eye);
  expectNear(a.home.eye, framed.eye);
  EXPECT_EQ(a.view_index, -1);
  EXPECT_EQ(a.levels, (std::vector<int>{3, 4, 4}));
  auto bad =
      render::initialViewerState(testScene(), kBounds, 1.0, {}, "side", render::Style::kShaded);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("\"front\", \"top\", auto"), std::string::npos)
      << bad.error().message;
}

// Orbit about +y by a: Rodrigues' rotation of the eye offset (0, 1, 5) by -a about +y; for
// a = 90 that is (-5, 1, 0). The distance to the target is kept; 360 degrees return.
TEST(ViewerControls, OrbitTurnsAboutTheTarget) {
  ViewerState s = state();
  const render::ViewerChange c = apply(s, act(ViewerActionKind::kOrbit, 90.0, 0.0));
  EXPECT_TRUE(c.camera);
  expectNear(s.camera.eye, {-5.0, 1.0, 0.0});
  expectNear(s.camera.target, {0.0, 0.0, 0.0});
  EXPECT_EQ(s.view_index, -1);  // moved off the named view
  apply(s, act(ViewerActionKind::kOrbit, 270.0, 0.0));
  expectNear(s.camera.eye, {0.0, 1.0, 5.0});
  // Elevation stops 1 degree short of the pole: eye direction at 89 degrees above the horizon.
  apply(s, act(ViewerActionKind::kOrbit, 0.0, 400.0));
  const glm::dvec3 d = glm::normalize(s.camera.eye - s.camera.target);
  EXPECT_NEAR(std::asin(d.y) * 180.0 / std::numbers::pi, 89.0, 1e-9);
  EXPECT_NEAR(glm::length(s.camera.eye - s.camera.target), std::sqrt(26.0), 1e-9);
}

// A straight-down named view ("top", up -z) orbits without NaN: the turn starts from its up.
TEST(ViewerControls, OrbitFromStraightAbove) {
  ViewerState s = state("top");
  apply(s, act(ViewerActionKind::kOrbit, 0.0, -45.0));
  EXPECT_TRUE(std::isfinite(s.camera.eye.x) && std::isfinite(s.camera.eye.z));
  EXPECT_NEAR(glm::length(s.camera.eye - s.camera.target), 6.0, 1e-9);
}

// Pan by (x, y) fractions of the view height h = 2 d tan(fov / 2): from the front view
// (d = sqrt(26), fov 45) a pan of (0.5, 0) moves eye and target by -0.5 h along the right axis.
TEST(ViewerControls, PanMovesEyeAndTargetTogether) {
  ViewerState s = state();
  const glm::dvec3 offset = s.camera.eye - s.camera.target;
  const glm::dvec3 f = glm::normalize(-offset);
  const glm::dvec3 r = glm::normalize(glm::cross(f, s.camera.up));
  const double h = 2.0 * std::sqrt(26.0) * std::tan(22.5 * std::numbers::pi / 180.0);
  apply(s, act(ViewerActionKind::kPan, 0.5, 0.0));
  expectNear(s.camera.target, -0.5 * h * r);
  expectNear(s.camera.eye - s.camera.target, offset);
}

// Zoom scales the distance, clamped to 1e-6..1e6 of the home distance; factors <= 0 are
// refused and leave the state alone; home restores the first camera.
TEST(ViewerControls, ZoomAndHome) {
  ViewerState s = state();
  apply(s, act(ViewerActionKind::kZoom, 0.5));
  EXPECT_NEAR(glm::length(s.camera.eye), 0.5 * std::sqrt(26.0), 1e-9);
  apply(s, act(ViewerActionKind::kZoom, 1e12));
  EXPECT_NEAR(glm::length(s.camera.eye), 1e6 * std::sqrt(26.0), 1e-3);
  const glm::dvec3 before = s.camera.eye;
  EXPECT_FALSE(render::applyViewerAction(s, act(ViewerActionKind::kZoom, 0.0), {}).ok());
  EXPECT_FALSE(render::applyViewerAction(s, act(ViewerActionKind::kZoom, -2.0), {}).ok());
  expectNear(s.camera.eye, before);
  apply(s, act(ViewerActionKind::kHome));
  expectNear(s.camera.eye, {0.0, 1.0, 5.0});
}

// Levels: with nothing selected every instance moves, each clamped to its own count; with a
// selection only that one; set K clamps; a change that changes nothing says so.
TEST(ViewerControls, LevelsPerInstanceOrAll) {
  ViewerState s = state();  // levels 1, 2, 3 of 3, 5, 5
  render::ViewerChange c = apply(s, act(ViewerActionKind::kLevelDelta, 0, 0, 2));
  EXPECT_TRUE(c.levels);
  EXPECT_EQ(s.levels, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(c.message, "every instance: levels 3..5");
  apply(s, act(ViewerActionKind::kSelect, 0, 0, 1));
  c = apply(s, act(ViewerActionKind::kLevelDelta, 0, 0, -10));
  EXPECT_EQ(s.levels, (std::vector<int>{3, 1, 5}));
  EXPECT_EQ(c.message, "instance 1: level 1 of 5");
  c = apply(s, act(ViewerActionKind::kLevelDelta, 0, 0, -1));
  EXPECT_FALSE(c.levels);  // already at level 1
  apply(s, act(ViewerActionKind::kSelect, 0, 0, render::kSelectNone));
  apply(s, act(ViewerActionKind::kLevelSet, 0, 0, 4));
  EXPECT_EQ(s.levels, (std::vector<int>{3, 4, 4}));
  EXPECT_FALSE(render::applyViewerAction(s, act(ViewerActionKind::kLevelSet, 0, 0, 0), {}).ok());
}

// Selection: next cycles 0, 1, 2, none, 0; prev from none goes to the last; an index out of
// range is refused.
TEST(ViewerControls, SelectionCycles) {
  ViewerState s = state();
  std::vector<std::int64_t> seen;
  for (int i = 0; i < 5; ++i) {
    apply(s, act(ViewerActionKind::kSelect, 0, 0, render::kSelectNext));
    seen.push_back(s.selected);
  }
  EXPECT_EQ(seen, (std::vector<std::int64_t>{0, 1, 2, render::kSelectNone, 0}));
  apply(s, act(ViewerActionKind::kSelect, 0, 0, render::kSelectNone));
  apply(s, act(ViewerActionKind::kSelect, 0, 0, render::kSelectPrev));
  EXPECT_EQ(s.selected, 2);
  EXPECT_FALSE(render::applyViewerAction(s, act(ViewerActionKind::kSelect, 0, 0, 3), {}).ok());
  EXPECT_EQ(s.selected, 2);
}

// Styles toggle and set; views by name, next (front, top, then the automatic framing), auto.
TEST(ViewerControls, StylesAndViews) {
  ViewerState s = state();
  EXPECT_TRUE(apply(s, act(ViewerActionKind::kStyleToggle)).style);
  EXPECT_EQ(s.style, render::Style::kPen);
  EXPECT_FALSE(apply(s, act(ViewerActionKind::kStyleSet, 0, 0, 1)).style);
  apply(s, act(ViewerActionKind::kStyleSet, 0, 0, 0));
  EXPECT_EQ(s.style, render::Style::kShaded);

  apply(s, act(ViewerActionKind::kViewNext));
  EXPECT_EQ(s.view_index, 1);
  expectNear(s.camera.up, {0.0, 0.0, -1.0});
  EXPECT_EQ(s.camera.fov_y_degrees, 30.0);
  apply(s, act(ViewerActionKind::kViewNext));
  EXPECT_EQ(s.view_index, -1);
  expectNear(s.camera.eye, s.automatic.eye);
  apply(s, act(ViewerActionKind::kView, 0, 0, 0, "front"));
  EXPECT_EQ(s.view_index, 0);
  EXPECT_FALSE(
      render::applyViewerAction(s, act(ViewerActionKind::kView, 0, 0, 0, "side"), testScene().views)
          .ok());
  EXPECT_EQ(s.view_index, 0);
  apply(s, act(ViewerActionKind::kQuit));
  EXPECT_TRUE(s.quit);
}

TEST(ViewerControls, EscapeDeselectsThenQuits) {
  // Escape with an instance selected only clears the selection (and redraws without the tint);
  // a second Escape, with nothing selected, quits.
  ViewerState s = state();
  apply(s, act(ViewerActionKind::kSelect, 0, 0, 1));
  ASSERT_EQ(s.selected, 1);
  const render::ViewerChange first = apply(s, act(ViewerActionKind::kEscape));
  EXPECT_EQ(s.selected, render::kSelectNone);
  EXPECT_TRUE(first.selection);
  EXPECT_TRUE(first.camera);
  EXPECT_FALSE(s.quit);
  apply(s, act(ViewerActionKind::kEscape));
  EXPECT_TRUE(s.quit);
}

// Every command of the syntax parses to its action; separators ';' and newlines, blank
// commands skipped.
TEST(ViewerScript, ParsesEveryCommand) {
  auto r = render::parseViewerScript(
      "orbit 30 -5; pan 0.1 +0.2\nzoom 0.5;; home; level +2; level -1; level 3; select 2;"
      "select next; select prev; select none; style; style pen; view back; view next;"
      "view auto; screenshot; screenshot out.png; quit\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const std::vector<ViewerAction>& a = *r;
  ASSERT_EQ(a.size(), 19u);
  EXPECT_EQ(a[0].kind, ViewerActionKind::kOrbit);
  EXPECT_EQ(a[0].a, 30.0);
  EXPECT_EQ(a[0].b, -5.0);
  EXPECT_EQ(a[1].kind, ViewerActionKind::kPan);
  EXPECT_EQ(a[1].b, 0.2);
  EXPECT_EQ(a[2].kind, ViewerActionKind::kZoom);
  EXPECT_EQ(a[3].kind, ViewerActionKind::kHome);
  EXPECT_EQ(a[4].kind, ViewerActionKind::kLevelDelta);
  EXPECT_EQ(a[4].n, 2);
  EXPECT_EQ(a[5].n, -1);
  EXPECT_EQ(a[6].kind, ViewerActionKind::kLevelSet);
  EXPECT_EQ(a[6].n, 3);
  EXPECT_EQ(a[7].n, 2);
  EXPECT_EQ(a[8].n, render::kSelectNext);
  EXPECT_EQ(a[9].n, render::kSelectPrev);
  EXPECT_EQ(a[10].n, render::kSelectNone);
  EXPECT_EQ(a[11].kind, ViewerActionKind::kStyleToggle);
  EXPECT_EQ(a[12].kind, ViewerActionKind::kStyleSet);
  EXPECT_EQ(a[12].n, 1);
  EXPECT_EQ(a[13].text, "back");
  EXPECT_EQ(a[14].kind, ViewerActionKind::kViewNext);
  EXPECT_EQ(a[15].text, "auto");
  EXPECT_EQ(a[16].text, "");
  EXPECT_EQ(a[17].text, "out.png");
  EXPECT_EQ(a[18].kind, ViewerActionKind::kQuit);
  EXPECT_TRUE(render::parseViewerScript("").ok());
  EXPECT_TRUE(render::parseViewerScript(" ;\n ;").value().empty());
}

// Malformed commands are refused with their 1-based number.
TEST(ViewerScript, ErrorsNameTheCommand) {
  for (const char* bad :
       {"home; orbit 1", "home; zoom -1", "home; zoom 0", "home; level 0", "home; level x",
        "home; select -1", "home; select +1", "home; style ink", "home; fly 3", "home; orbit 1 nan",
        "home; screenshot a b", "home; quit now", "home; view", "home; level 1e3"}) {
    auto r = render::parseViewerScript(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().code, ErrorCode::kParseError);
    EXPECT_NE(r.error().message.find("command 2"), std::string::npos) << r.error().message;
  }
}

}  // namespace
