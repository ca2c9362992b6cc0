// The grasp, the scoring against ground truth, and poses.json.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include "common/errors.h"
#include "common/rng.h"
#include "common/units.h"
#include "io/evaluation.h"
#include "io/poses_io.h"
#include "perception/grasp.h"
#include "perception/model_cloud.h"
#include "tests/common/input_errors.h"

namespace traytwin::io {

using perception::FrameResult;
using perception::Grasp;
using perception::GraspOptions;
using perception::GroundTruth;
using perception::ModelCloud;
using perception::PartResult;
using perception::PartStatus;
using perception::PartTruth;
using perception::PlanGrasp;
using perception::SampleCylinder;
using perception::TrayPrior;
namespace {

const PartDims kPart{0.005, 0.030};
const GripperShape kGripper{0.017, 0.012};
const Eigen::Vector3d kUp = Eigen::Vector3d::UnitZ();
const Eigen::Vector3d kDiagonal = Eigen::Vector3d(1, 1, 0).normalized();

Eigen::Isometry3d Leaning(double tilt, double azimuth) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d u(std::cos(azimuth), std::sin(azimuth), 0);
  X.linear() = Eigen::AngleAxisd(tilt, kUp.cross(u)).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.01, 0.02, 0.0);
  return X;
}

TEST(Grasp, UprightPartIsClosedOnAcrossTheTrayDiagonal) {
  const Grasp g = PlanGrasp(Leaning(0, 0), kPart, kGripper, kUp, kDiagonal, GraspOptions{}, 0.001);
  EXPECT_NEAR(std::fabs(g.closing_W.dot(kDiagonal)), 1.0, 1e-12);
  EXPECT_NEAR(g.width, 0.010, 1e-12);
  EXPECT_TRUE(g.fits);
  EXPECT_NEAR(g.p_W.z(), 0.015 - 0.006, 1e-12);  // on the axis, 6 mm below the top
  EXPECT_GE(g.yaw, -M_PI / 2);
  EXPECT_LT(g.yaw, M_PI / 2);
}

TEST(Grasp, LeaningPartIsClosedOnAcrossItsLean) {
  const Eigen::Isometry3d X = Leaning(12 * kRadPerDeg, 0.7);
  const Grasp g = PlanGrasp(X, kPart, kGripper, kUp, kDiagonal, GraspOptions{}, 0.001);
  EXPECT_NEAR(g.closing_W.dot(X.linear().col(2)), 0.0, 1e-12);  // across the axis
  EXPECT_NEAR(g.closing_W.z(), 0.0, 1e-12);                     // horizontal
  EXPECT_NEAR(g.width, 0.010, 1e-9);
  EXPECT_TRUE(g.fits);
  // the grasp point lies on the axis
  const Eigen::Vector3d r = g.p_W - X.translation();
  EXPECT_LT((r - r.dot(X.linear().col(2)) * X.linear().col(2)).norm(), 1e-12);
}

TEST(Grasp, APartWiderThanTheOpeningDoesNotFit) {
  const Grasp g =
      PlanGrasp(Leaning(0, 0), {0.0078, 0.03}, kGripper, kUp, kDiagonal, GraspOptions{}, 0.001);
  EXPECT_FALSE(g.fits);  // 15.6 mm + 1 mm per jaw > 17 mm
  EXPECT_TRUE(std::regex_search(g.reason, std::regex(R"(15\.6 mm across)"))) << g.reason;
}

PartTruth TruthAt(int row, int col, const Eigen::Isometry3d& X) {
  PartTruth t;
  t.hole = {row, col};
  t.X_WP = X;
  t.axis_W = X.linear().col(2);
  t.top_W = X * Eigen::Vector3d(0, 0, 0.015);
  t.bottom_W = X * Eigen::Vector3d(0, 0, -0.015);
  t.bbox = {10, 10, 20, 25};
  return t;
}

PartResult PosedAt(int row, int col, const Eigen::Isometry3d& X) {
  PartResult r;
  r.hole = {row, col};
  r.found = true;
  r.status = PartStatus::kOk;
  r.X_WP = X;
  r.axis_W = X.linear().col(2);
  r.grasp = PlanGrasp(X, kPart, kGripper, kUp, kDiagonal, GraspOptions{}, 0.001);
  return r;
}

TEST(Evaluation, MeasuresGraspAndAxisErrorsAndCountsEmptyHoles) {
  const Eigen::Isometry3d truth = Leaning(5 * kRadPerDeg, 1.0);
  Eigen::Isometry3d shifted = truth;
  shifted.translation() += Eigen::Vector3d(0.001, 0, 0);  // 1 mm off, same axis direction
  Eigen::Isometry3d turned = truth;
  turned.linear() = Eigen::AngleAxisd(2 * kRadPerDeg, Eigen::Vector3d::UnitX()) * truth.linear();
  GroundTruth gt;
  gt.parts = {TruthAt(0, 0, truth), TruthAt(0, 1, truth)};
  PosesFile poses;
  poses.part = kPart;
  PartResult empty_claimed = PosedAt(0, 2, truth);  // no part there
  poses.parts = {PosedAt(0, 0, shifted), PosedAt(0, 1, turned), empty_claimed};
  poses.detections = {{cv::Rect(10, 10, 11, 16), 1.0, {}}, {cv::Rect(100, 100, 10, 10), 0.5, {}}};
  const Evaluation e = Evaluate(poses, gt, SampleCylinder(0.005, 0.030, 3000, 1));
  ASSERT_EQ(e.parts.size(), 3u);
  EXPECT_NEAR(e.parts[0].grasp_error, 0.001 * std::sqrt(1 - std::pow(truth.linear()(0, 2), 2)),
              1e-9);
  EXPECT_NEAR(e.parts[0].axis_error, 0.0, 1e-9);
  EXPECT_NEAR(e.parts[1].axis_error, std::acos(turned.linear().col(2).dot(truth.linear().col(2))),
              1e-9);
  // a 1 mm shift across the axis: ADD-S counts only its part across the surface (about 2/pi of
  // it on the side, almost none on the caps); MSSD the whole millimetre
  EXPECT_GT(e.parts[0].add_s, 0.4e-3);
  EXPECT_LT(e.parts[0].add_s, 0.8e-3);
  EXPECT_NEAR(e.parts[0].mssd, 0.001, 0.0001);
  EXPECT_EQ(e.present, 2);
  EXPECT_EQ(e.posed, 2);
  EXPECT_EQ(e.false_found, 1);
  EXPECT_EQ(e.recall, 1.0);
  EXPECT_NEAR(e.precision.value_or(-1), 2.0 / 3, 1e-12);
  EXPECT_EQ(e.detection_tp, 1);  // the second box matches nothing
  EXPECT_NEAR(e.detection_recall.value_or(-1), 0.5, 1e-12);
  EXPECT_NEAR(e.diameter, std::hypot(0.010, 0.030), 0.0005);
}

// MSSD as BOP defines it for a part symmetric about its axis: the largest distance between the
// model's points under the two poses, minimised over turns about the axis (BOP's sampling:
// ceil(pi / 0.01) = 315 turns), here measured at every point and every turn. Evaluate must give
// this, poses near and far.
double MssdByDefinition(const ModelCloud& m, const Eigen::Isometry3d& est,
                        const Eigen::Isometry3d& gt) {
  double best = INFINITY;
  for (int k = 0; k < 315; ++k) {
    const Eigen::Isometry3d sym =
        gt * Eigen::AngleAxisd(k * 2 * M_PI / 315, Eigen::Vector3d::UnitZ());
    double worst = 0;
    for (const auto& p : m.points) worst = std::max(worst, (est * p - sym * p).squaredNorm());
    best = std::min(best, worst);
  }
  return std::sqrt(best);
}

TEST(Evaluation, MssdIsExactlyTheLargestDistanceMinimisedOverTurnsAboutTheAxis) {
  const ModelCloud model = SampleCylinder(0.005, 0.030, 2000, 1);
  Rng rng(3);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Isometry3d truth =
        Leaning(rng.Uniform(0, 15 * kRadPerDeg), rng.Uniform(0, 2 * M_PI));
    // from a tenth of a millimetre and degree off to a part upside down 20 mm away
    const double scale = std::pow(10.0, rng.Uniform(-1, 1.3));
    const Eigen::Vector3d axis =
        Eigen::Vector3d{rng.Normal(), rng.Normal(), rng.Normal()}.normalized();
    const double angle = scale * kRadPerDeg * rng.Uniform(0, 9);
    const Eigen::Vector3d move =
        scale * 1e-3 * Eigen::Vector3d{rng.Normal(), rng.Normal(), rng.Normal()};
    Eigen::Isometry3d est = truth;
    est.linear() = Eigen::AngleAxisd(angle, axis) * truth.linear();
    est.translation() += move;
    GroundTruth gt;
    gt.parts = {TruthAt(0, 0, truth)};
    PosesFile poses;
    poses.part = kPart;
    poses.parts = {PosedAt(0, 0, est)};
    const Evaluation e = Evaluate(poses, gt, model);
    ASSERT_EQ(e.parts.size(), 1u);
    // to a picometre: the same sums, composed in another order
    EXPECT_NEAR(e.parts[0].mssd, MssdByDefinition(model, est, truth), 1e-12) << "trial " << trial;
  }
}

TEST(PosesFile, WriteThenReadKeepsEveryPartAndNeverWritesNaN) {
  FrameResult result;
  result.parts = {PosedAt(0, 0, Leaning(3 * kRadPerDeg, 0.2))};
  PartResult missing;
  missing.hole = {0, 1};
  missing.status = PartStatus::kTooFewPoints;
  missing.reason = "detected in the image, but only 0 depth points";
  missing.rmse = NAN;  // never written as such
  result.parts.push_back(missing);
  result.timing_ms = {{"total", 12.5}};
  TrayPrior tray;
  tray.holes = {{{0, 0}, Eigen::Vector3d::Zero()}, {{0, 1}, Eigen::Vector3d::Zero()}};
  const std::string path =
      (std::filesystem::temp_directory_path() / "traytwin_poses_test.json").string();
  WritePoses(path, result, tray, "classical", kPart, "");
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("NaN"), std::string::npos);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  const PosesFile back = ReadPoses(path);
  ASSERT_EQ(back.parts.size(), 2u);
  EXPECT_EQ(back.parts[0].status, PartStatus::kOk);
  EXPECT_LT((back.parts[0].grasp.p_W - result.parts[0].grasp.p_W).norm(), 1e-12);
  EXPECT_EQ(back.parts[1].status, PartStatus::kTooFewPoints);
  EXPECT_EQ(back.parts[1].reason, missing.reason);
  EXPECT_DOUBLE_EQ(back.timing_ms.at("total"), 12.5);
  std::ofstream(path) << "{\"detector\": 3}";
  EXPECT_THROW(ReadPoses(path), InputError);
}

using ::testing::HasSubstr;
using ::testing::Not;

// poses.json of `result` at a temporary path.
std::string WrittenPoses(const FrameResult& result, const std::string& name) {
  TrayPrior tray;
  for (const PartResult& r : result.parts) tray.holes.push_back({r.hole, Eigen::Vector3d::Zero()});
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  WritePoses(path, result, tray, "classical", kPart, "");
  return path;
}

std::string ReadError(const std::string& path, const TrayPrior* tray = nullptr) {
  return test_files::ErrorOf([&] { ReadPoses(path, tray); });
}

TEST(PosesFile, AHoleListedTwiceIsRefusedNamingTheHoleAndTheFile) {
  FrameResult result;
  result.parts = {PosedAt(0, 0, Leaning(3 * kRadPerDeg, 0.2)), PosedAt(1, 2, Leaning(0, 0)),
                  PosedAt(0, 0, Leaning(0, 0))};
  const std::string path = WrittenPoses(result, "traytwin_poses_twice.json");
  EXPECT_THAT(ReadError(path), HasSubstr("traytwin_poses_twice.json: parts[2].hole: hole [0, 0] is "
                                         "listed twice (first at parts[0].hole)"));
  // and in memory
  PosesFile poses;
  poses.parts = result.parts;
  EXPECT_THROW(Evaluate(poses, GroundTruth{}, SampleCylinder(0.005, 0.030, 300, 1)), InputError);
}

TEST(PosesFile, HolesStatusesAndPosesAreChecked) {
  FrameResult result;
  result.parts = {PosedAt(0, 0, Leaning(3 * kRadPerDeg, 0.2)), PosedAt(1, 2, Leaning(0, 0))};
  const std::string path = WrittenPoses(result, "traytwin_poses_checked.json");
  TrayPrior tray;
  tray.rows = 2;
  tray.cols = 2;
  EXPECT_THAT(ReadError(path, &tray),
              HasSubstr("traytwin_poses_checked.json: parts[1].hole: hole [1, 2] is outside the 2 "
                        "x 2 tray; rows 0-1, cols 0-1"));
  nlohmann::json j;
  std::ifstream(path) >> j;
  const auto error_of = [&](const nlohmann::json& changed) {
    std::ofstream(path) << changed.dump();
    return ReadError(path);
  };
  nlohmann::json k = j;
  k["parts"][1]["status"] = std::string(300, 'z');
  const std::string status = error_of(k);
  EXPECT_THAT(status, HasSubstr("parts[1].status: unknown status '" + std::string(40, 'z') +
                                "...'; known: ok, not found, too few points"));
  // the 300 characters are cut to the excerpt, whatever the scratch directory's path adds
  EXPECT_THAT(status, Not(HasSubstr(std::string(41, 'z'))));
  k = j;
  k["parts"][0]["X_WP"] = nullptr;
  EXPECT_THAT(error_of(k),
              HasSubstr("parts[0].status: ok needs X_WP, axis_W, grasp_W and yaw_rad"));
  k = j;
  k["parts"][0]["X_WP"][0][0] = 2.0;
  EXPECT_THAT(error_of(k), HasSubstr("parts[0].X_WP: is not a rigid transform"));
  k = j;
  k["parts"][0]["rmse_mm"] = -1;
  EXPECT_THAT(error_of(k), HasSubstr("parts[0].rmse_mm: -1 is out of range; allowed [0, inf] mm"));
  EXPECT_EQ(error_of(j), "no error");
}

TEST(Evaluation, AnEmptyPartsListMissesEveryTruePart) {
  GroundTruth gt;
  gt.parts = {TruthAt(0, 0, Leaning(0, 0)), TruthAt(0, 1, Leaning(0, 0)),
              TruthAt(2, 3, Leaning(0, 0))};
  const Evaluation e = Evaluate(PosesFile{}, gt, SampleCylinder(0.005, 0.030, 300, 1));
  EXPECT_EQ(e.present, 3);
  EXPECT_EQ(e.found, 0);
  EXPECT_EQ(e.posed, 0);
  EXPECT_EQ(e.recall, 0.0);
  ASSERT_EQ(e.parts.size(), 3u);
  EXPECT_TRUE(e.parts[2].present);
  EXPECT_EQ(e.parts[2].status, "not_listed");
  // nothing posed: no median, no precision; null in JSON, n/a in the summary, never 0
  EXPECT_FALSE(e.precision);
  EXPECT_EQ(e.grasp_error.count, 0);
  const nlohmann::json j = EvaluationToJson(e);
  EXPECT_TRUE(j["grasp_error_mm"]["median"].is_null());
  EXPECT_TRUE(j["axis_error_deg"]["p95"].is_null());
  EXPECT_TRUE(j["precision"].is_null());
  EXPECT_EQ(j["recall"], 0.0);
  EXPECT_EQ(j["parts_present"], 3);
  const std::string summary = EvaluationSummary(e);
  EXPECT_THAT(summary, HasSubstr("3 present, 0 found, 0 posed (recall 0.000, precision n/a)"));
  EXPECT_THAT(summary, HasSubstr("grasp point to true axis: n/a"));
  EXPECT_EQ(summary.find("0.00 mm"), std::string::npos) << summary;
}

TEST(Evaluation, NoTruePartGivesNoRecallRatherThanZero) {
  const Evaluation e = Evaluate(PosesFile{}, GroundTruth{}, SampleCylinder(0.005, 0.030, 300, 1));
  EXPECT_FALSE(e.recall);
  EXPECT_FALSE(e.bop_mssd_recall);
  EXPECT_FALSE(e.detection_recall);
  const nlohmann::json j = EvaluationToJson(e);
  EXPECT_TRUE(j["recall"].is_null());
  EXPECT_TRUE(j["add_s"][0]["recall"].is_null());
  EXPECT_THAT(EvaluationSummary(e), HasSubstr("ADD-S recall at 1/2/3 mm: n/a n/a n/a"));
}

}  // namespace
}  // namespace traytwin::io
