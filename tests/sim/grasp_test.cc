// The closed loop's acceptance tests (ctest -L grasp): the default tray end to end with the
// physics scorer and the d415 depth noise, and how often the fast geometric scorer agrees with
// the physics.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/rng.h"
#include "common/units.h"
#include "sim/geometric_scorer.h"
#include "sim/gl_context.h"
#include "sim/mujoco_runtime.h"
#include "sim/pick_video.h"
#include "sim/tray_run.h"
#include "tests/sim/pick_helpers.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::sim {
namespace {

class DefaultTrayEndToEnd : public ::testing::TestWithParam<int> {};

TEST_P(DefaultTrayEndToEnd, PhysicsPicksAtLeast98PercentOfTheParts) {
  Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
  ASSERT_EQ(scene.camera.depth_model, DepthModel::kD415);
  scene.seed = GetParam();
  Cell cell(scene);
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Renderer renderer(cell.model());
  RunOptions options;
  options.scorer = Scorer::kPhysics;
  options.record_failures = false;
  const RunReport rep = RunTray(cell, renderer, options);
  ASSERT_EQ(rep.parts.size(), 64u);
  EXPECT_TRUE(rep.settle.all_at_rest && rep.settle.all_in_hole);
  std::map<std::string, int> failures;
  for (const PartRun& p : rep.parts) {
    if (!p.success) ++failures[FailureName(p.failure)];
  }
  std::printf("seed %d: %d of 64 picked (%d attempted)", scene.seed, rep.succeeded, rep.attempted);
  for (const auto& [reason, n] : failures) std::printf(", %s %d", reason.c_str(), n);
  std::printf("\n");
  EXPECT_GE(rep.succeeded, 0.98 * 64) << "seed " << scene.seed;
  EXPECT_TRUE(rep.phantoms.empty());
  EXPECT_TRUE(TakeMujocoWarnings().empty());
}

INSTANTIATE_TEST_SUITE_P(Seeds, DefaultTrayEndToEnd, ::testing::Values(1, 2, 4));

// A tighter tray than the default: 10 x 10 holes at 20 mm pitch, 14 mm holes. The pads span
// 23 mm along the closing direction, so a neighbour leaning towards a part can stand where the
// rule's yaw (across the lean, or along the diagonal when upright) puts a pad.
RunReport TightTray(int seed, Scorer scorer, int yaw_candidates) {
  Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
  scene.tray.rows = scene.tray.cols = 10;
  scene.tray.pitch = 0.020;
  scene.seed = seed;
  scene.perception.grasp.yaw_candidates = yaw_candidates;
  Cell cell(scene);
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Renderer renderer(cell.model());
  RunOptions options;
  options.scorer = scorer;
  options.record_failures = false;
  return RunTray(cell, renderer, options);
}

int Count(const RunReport& rep, PickFailure failure) {
  return static_cast<int>(std::count_if(rep.parts.begin(), rep.parts.end(), [&](const PartRun& p) {
    return !p.success && p.failure == failure;
  }));
}

// A pick knocks the next part to be picked over to lean 10 deg in its hole (a scripted nudge
// after the first pick). Perceived once, its pick goes to where it stood; perceived again
// before every pick, it is picked where it leans now.
RunReport NudgedTray(control::Reperceive policy, int* nudged) {
  Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
  scene.pick.reperceive = policy;
  Cell cell(scene);
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Renderer renderer(cell.model());
  const Layout& layout = cell.layout();
  const int second_hole = PickOrder(scene, layout)[1];
  *nudged = -1;
  for (int k = 0; k < cell.num_parts(); ++k) {
    if (layout.parts[k].hole_index == second_hole) *nudged = k;
  }
  RunOptions options;
  options.scorer = Scorer::kGeometric;
  options.record_failures = false;
  options.after_pick = [&](Cell& c, PickSimulator&, int) {
    if (*nudged < 0 || c.PartPose(*nudged).translation().z() < -1) return;
    // its bottom on the hole's floor, 1.5 mm off the centre, leaning 10 deg the other way
    // about the tray's x axis: its grasp point moves 4 mm
    const Eigen::Isometry3d X_WH = layout.holes[second_hole].X_WH;
    const Eigen::Vector3d lean_dir = X_WH.linear() * Eigen::Vector3d(1, 0, 0);
    const Eigen::Vector3d up = X_WH.linear().col(2);
    const Eigen::Vector3d bottom = X_WH.translation() - layout.hole.depth * up - 0.0015 * lean_dir;
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(10 * kRadPerDeg, up.cross(lean_dir)).toRotationMatrix() * X_WH.linear();
    const Eigen::Vector3d centre = bottom + 0.5 * layout.part.length * R.col(2);
    const Eigen::Quaterniond q(R);
    mjData* d = c.data();
    const int a = c.part_joint(*nudged).qpos;
    const double qpos[7] = {centre.x(), centre.y(), centre.z(), q.w(), q.x(), q.y(), q.z()};
    std::copy(qpos, qpos + 7, d->qpos + a);
    mj_kinematics(c.model(), d);
  };
  return RunTray(cell, renderer, options);
}

TEST(Reperceive, EveryPickPicksANudgedNeighbourWhereItIsNow) {
  int nudged = -1;
  const RunReport once = NudgedTray(control::Reperceive::kOnce, &nudged);
  ASSERT_GE(nudged, 0);
  EXPECT_EQ(once.reperceptions, 0);
  EXPECT_FALSE(once.parts[nudged].success) << "the stale pose should have missed";
  std::printf("perceived once: %s: %s\n", FailureName(once.parts[nudged].failure),
              once.parts[nudged].detail.c_str());
  const RunReport every = NudgedTray(control::Reperceive::kEveryPick, &nudged);
  EXPECT_EQ(every.reperceive, control::Reperceive::kEveryPick);
  EXPECT_EQ(every.reperceptions, every.attempted - 1);
  const PartRun& p = every.parts[nudged];
  EXPECT_TRUE(p.success) << p.perception_status << ": " << p.detail;
  // posed in the new frame: the grasp within what a 1 m frame gives (sub-millimetre)
  EXPECT_TRUE(p.posed);
  EXPECT_LT(p.grasp_error, 0.001);
  EXPECT_GE(every.succeeded, once.succeeded);
  // after a failure the cell looks again; no failure, no second frame
  const RunReport after = NudgedTray(control::Reperceive::kAfterFailure, &nudged);
  EXPECT_EQ(
      after.reperceptions,
      static_cast<int>(std::count_if(after.parts.begin(), after.parts.end(), [&](const PartRun& r) {
        return r.attempted && !r.success && r.order + 1 < after.attempted;
      })));
}

TEST(TightTray, GraspsChosenAgainstTheNeighboursLandNoPadOnOne) {
  int rule_crashes = 0;
  for (int seed : {1, 2}) {
    const RunReport rep = TightTray(seed, Scorer::kPhysics, 36);
    ASSERT_EQ(rep.parts.size(), 100u);
    std::printf("seed %d: %d of 100 picked, %d on a neighbour\n", seed, rep.succeeded,
                Count(rep, PickFailure::kJawOnNeighbour));
    EXPECT_EQ(Count(rep, PickFailure::kJawOnNeighbour), 0) << "seed " << seed;
    EXPECT_GE(rep.succeeded, 99) << "seed " << seed;
    // the geometric scorer on the same grasps: the verdicts the physics gives, part by part
    const RunReport geometric = TightTray(seed, Scorer::kGeometric, 36);
    int agree = 0;
    for (size_t k = 0; k < rep.parts.size(); ++k)
      agree += rep.parts[k].success == geometric.parts[k].success;
    EXPECT_GE(agree, 98) << "seed " << seed << ": the geometric scorer agrees with the physics on "
                         << agree << " of 100";
    // the same trays with the rule's yaw alone: its pads on a neighbour, each where the search
    // run on the true poses finds a clear closing direction
    const RunReport rule = TightTray(seed, Scorer::kGeometric, 0);
    const int crashes = Count(rule, PickFailure::kJawOnNeighbour);
    EXPECT_EQ(rule.jaw_on_neighbour_with_a_clear_yaw, crashes) << "seed " << seed;
    rule_crashes += crashes;
  }
  std::printf("the rule's yaw alone: %d pads on a neighbour\n", rule_crashes);
  EXPECT_GT(rule_crashes, 0)
      << "these trays no longer test the search: the rule's yaw clears them too";
  EXPECT_TRUE(TakeMujocoWarnings().empty());
}

// The video of a failed pick shows the part: dark pixels (the blackened steel) fill much of the
// middle of its frames, where the camera looks at the part's hole.
TEST(PickVideo, AFailedPickIsFilmedWithThePartInView) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Cell cell(LoadScene(test_scenes::SceneFile("default.yaml")));
  cell.Settle();
  PickSimulator picker(&cell);
  const int k = 27;
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(test_picks::TrueClosing(cell, k));
  const control::PickTarget target = test_picks::TrueGrasp(cell, picker, k, 0.010 * across);
  const control::PickPlan plan = test_picks::PlanFromPark(cell, target);
  ASSERT_TRUE(plan.ok) << plan.reason;
  PickRecording recording;
  const PickOutcome out = picker.Execute(k, plan, &recording);
  ASSERT_FALSE(out.success);
  ASSERT_GT(recording.qpos.size(), 20u);
  const std::string stem =
      (std::filesystem::temp_directory_path() / "traytwin_pick_video_test").string();
  std::filesystem::remove_all(stem);
  const PickVideo video = WritePickVideo(cell, recording, target.yaw, stem, "test");
  EXPECT_EQ(video.frames, static_cast<int>(recording.qpos.size()));
  // VP8 in WebM, which browsers play (Debian's FFmpeg encodes it with libvpx)
  EXPECT_TRUE(video.webm) << "no VP8 encoder: the frames went to " << video.path;
  std::vector<cv::Mat> frames;
  if (video.webm) {
    cv::VideoCapture in(video.path);
    for (cv::Mat f; in.read(f);) frames.push_back(f.clone());
  } else {
    frames.push_back(cv::imread(stem + "/frame_0000.png"));
  }
  ASSERT_FALSE(frames.empty());
  // lit blackened steel: dark but not the black of empty space
  auto PartPixels = [](const cv::Mat& image) {
    const cv::Mat middle =
        image(cv::Rect(image.cols / 3, image.rows / 3, image.cols / 3, image.rows / 3));
    int n = 0;
    for (int y = 0; y < middle.rows; ++y) {
      for (int x = 0; x < middle.cols; ++x) {
        const cv::Vec3b p = middle.at<cv::Vec3b>(y, x);
        const int hi = std::max({p[0], p[1], p[2]});
        n += hi >= 4 && hi < 50;
      }
    }
    return static_cast<double>(n) / middle.total();
  };
  const double part_share = PartPixels(frames.front());
  std::printf("part pixels in the middle of the first frame: %.1f %%\n", 100 * part_share);
  EXPECT_GT(part_share, 0.05) << "the middle of the first frame shows no part";
  // the jaws come down into view and go again: some frame differs from the first
  double changed = 0;
  for (const cv::Mat& f : frames) {
    cv::Mat diff;
    cv::absdiff(frames.front(), f, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    changed = std::max(changed, static_cast<double>(cv::countNonZero(diff > 20)) / diff.total());
  }
  std::printf("most pixels changed from the first frame: %.1f %%\n", 100 * changed);
  EXPECT_GT(changed, 0.01);
}

// How often the two scorers agree on grasps drawn around the parts' true ones: each scored by
// both from the same settled tray. `draw(i, rng)` gives trial i's part, its grasp point's
// offset and its yaw from the true closing direction.
struct Agreement {
  int trials = 0, agree = 0, physics_successes = 0;
};
Agreement ScoreBoth(Cell& cell, int trials, uint64_t seed,
                    const std::function<void(int, Rng&, int*, Eigen::Vector3d*, double*)>& draw) {
  cell.Settle();
  const test_picks::CellState settled(cell);
  Rng rng(seed);
  Agreement out;
  std::map<std::string, int> confusion;
  for (int i = 0; i < trials; ++i) {
    settled.Restore(cell);
    PickSimulator picker(&cell);
    int k = 0;
    Eigen::Vector3d offset;
    double yaw = 0;
    draw(i, rng, &k, &offset, &yaw);
    const control::PickPlan plan =
        test_picks::PlanFromPark(cell, test_picks::TrueGrasp(cell, picker, k, offset, yaw));
    EXPECT_TRUE(plan.ok) << plan.reason;
    if (!plan.ok) continue;
    const PickOutcome geometric = ScoreGeometric(GeometricPickOf(cell, picker, k, plan));
    const PickOutcome physics = picker.Execute(k, plan);
    ++out.trials;
    out.agree += physics.success == geometric.success;
    out.physics_successes += physics.success;
    ++confusion[std::string(FailureName(physics.failure)) + " / " + FailureName(geometric.failure)];
    if (physics.success != geometric.success) {
      std::printf("disagree: grasp %d, part %d, yaw %.1f deg: physics %s (%s); geometric %s (%s)\n",
                  i, k, yaw / kRadPerDeg, FailureName(physics.failure), physics.detail.c_str(),
                  FailureName(geometric.failure), geometric.detail.c_str());
    }
  }
  std::printf("physics / geometric outcome over %d grasps:\n", out.trials);
  for (const auto& [pair, n] : confusion) std::printf("  %-36s %4d\n", pair.c_str(), n);
  std::printf("agreement %.1f %%; physics success %.1f %%\n",
              100.0 * out.agree / std::max(1, out.trials),
              100.0 * out.physics_successes / std::max(1, out.trials));
  return out;
}

// Grasps around each part's true one, as perception's would fall: three in four off by
// |N(0, 2 mm)| in a random direction, the yaw by N(0, 8 deg) and the height by N(0, 1 mm);
// every fourth a gross error of 8-14 mm and up to 90 degrees.
// A neighbour leaning away from the part: its top face tilts with it, so the face's rim on
// the side towards the pad stands r sin(tilt) above where the axis ends. A pad that comes
// down onto that rim lands on the neighbour; 0.2 mm to the side it passes.
TEST(GeometricScorer, APadLandsOnALeaningNeighboursRaisedRim) {
  GeometricPick pick;
  pick.descent = 0.020;
  pick.tray_top_z = -0.050;
  pick.part = {0.005, 0.030};
  pick.hole_clearance = 0.001;
  // the target upright between the jaws, its top level with the pads' top
  pick.X_W_target.translation() = Eigen::Vector3d(0, 0, pick.gripper.pad_height - 0.015);
  const double tilt = 12 * kRadPerDeg, r = pick.part.radius;
  const Eigen::Vector3d axis(std::sin(tilt), 0, std::cos(tilt));
  // the axis ends half the rim's rise below the pads' bottom; the raised rim lies under the
  // right pad, across its thickness (8.5-11.5 mm from the grasp axis)
  auto With = [&](double rim_x) {
    const Eigen::Vector3d top(rim_x + r * std::cos(tilt), 0, -0.5 * r * std::sin(tilt));
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();
    X.translation() = top - 0.5 * pick.part.length * axis;
    GeometricPick g = pick;
    g.X_W_neighbours = {X};
    return ScoreGeometric(g);
  };
  const PickOutcome on_rim = With(0.010);
  EXPECT_EQ(on_rim.failure, PickFailure::kJawOnNeighbour) << on_rim.detail;
  EXPECT_NE(on_rim.detail.find("the right pad meets a neighbouring part"), std::string::npos)
      << on_rim.detail;
  // outside the pad's outer face by 0.2 mm: it passes, and the part is held
  const PickOutcome beside = With(0.5 * pick.gripper.opening + pick.gripper.pad_thickness + 0.0002);
  EXPECT_TRUE(beside.success) << FailureName(beside.failure) << ": " << beside.detail;
}

TEST(Scorers, GeometricAgreesWithPhysicsOnAtLeast98PercentOfGrasps) {
  Cell cell(LoadScene(test_scenes::SceneFile("default.yaml")));
  const Agreement a =
      ScoreBoth(cell, 300, 1, [&](int i, Rng& rng, int* k, Eigen::Vector3d* offset, double* yaw) {
        *k = i % cell.num_parts();
        const bool gross = i % 4 == 3;
        const double r = gross ? rng.Uniform(0.008, 0.014) : std::fabs(0.002 * rng.Normal());
        *yaw =
            gross ? rng.Uniform(-90 * kRadPerDeg, 90 * kRadPerDeg) : 8 * kRadPerDeg * rng.Normal();
        const double angle = rng.Uniform(0, 2 * M_PI);
        *offset = Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), 0.001 * rng.Normal());
      });
  ASSERT_EQ(a.trials, 300);
  // a mix the scorers can disagree on: neither nearly all successes nor nearly all failures
  EXPECT_GT(a.physics_successes, a.trials / 3);
  EXPECT_LT(a.physics_successes, a.trials * 9 / 10);
  EXPECT_GE(a.agree, 0.98 * a.trials);
}

// The grasp search's closing directions: any yaw over the half circle, the grasp point off by
// |N(0, 1 mm)|, on the tight tray (10 x 10 holes at 20 mm pitch) where the yaw decides whether a
// pad meets a neighbour. (Three misses are grazes, the pads within 0.1 mm of a neighbour or
// clipping its top edge by under 0.4 mm; one a 4.4 N press on a neighbour the settled poses put
// nowhere near the pads;
// 97.5-98.5 % over other seeds of these draws.)
TEST(Scorers, GeometricAgreesWithPhysicsOnTheSearchsYawsInATightTray) {
  Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
  scene.tray.rows = scene.tray.cols = 10;
  scene.tray.pitch = 0.020;
  Cell cell(scene);
  const Agreement a =
      ScoreBoth(cell, 200, 2, [&](int i, Rng& rng, int* k, Eigen::Vector3d* offset, double* yaw) {
        *k = (37 * i) % cell.num_parts();
        const double r = std::fabs(0.001 * rng.Normal());
        *yaw = rng.Uniform(-90 * kRadPerDeg, 90 * kRadPerDeg);
        const double angle = rng.Uniform(0, 2 * M_PI);
        *offset = Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), 0);
      });
  ASSERT_EQ(a.trials, 200);
  EXPECT_GT(a.physics_successes, a.trials / 3);
  EXPECT_LT(a.physics_successes, a.trials);
  EXPECT_GE(a.agree, 0.98 * a.trials);
}

}  // namespace
}  // namespace traytwin::sim
