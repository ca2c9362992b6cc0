#pragma once
/// The options of the tray's localisation (tray_localisation.h), on their own so that the
/// perception options can hold them without the frame's image types.

#include <cmath>
#include <string>

#include "common/yaml_fields.h"

namespace traytwin::perception {

struct TrayLocalisationOptions {
  /// How far each of the two given poses (the camera's, the tray's) may be off its true one:
  /// moved by up to `max_position_error` and turned by up to `max_rotation_error`. The search
  /// covers both at once: every point of the tray may be off by the sum of both moves, both
  /// turns times their lever (the camera's distance, the tray's half diagonal). Defaults: 5 mm
  /// and 1 deg, beyond the 3 mm and 0.5 deg of calibration error the cell is specified for.
  double max_position_error = 0.005;
  double max_rotation_error = 1.0 * M_PI / 180;
  /// A depth point lies on the top face when it is within this many standard deviations of
  /// the sensor's noise at its depth (along the face's normal), and a sample in the image is
  /// hidden when the depth beyond it is nearer than the face by as much. 3: 0.3 % of true
  /// points are lost.
  double inlier_sigmas = 3.0;
  /// Tukey's biweight, in robust standard deviations of each kind of residual: 4.685 keeps
  /// 95 % efficiency on Gaussian errors and gives no weight to farther outliers.
  double tukey_constant = 4.685;
  /// RANSAC stops when a sample of three top-face points has been drawn with this probability,
  /// at the top face's share of the points searched (its area over the searched area, halved
  /// for what the parts hide).
  double ransac_confidence = 0.999;
  /// At most this many depth points for the precise fit (a regular subset of pixels beyond it),
  /// a quarter of them for the coarse steps: every pixel of the default tray at 1 m, whose top
  /// face's tilt is then known to sensor sigma / (sqrt(n) x tray size), 0.01 deg.
  int max_points = 80000;
  /// Edge samples are this far apart along each predicted rim and outline, pixels: 2, so that
  /// no two read the same pixels on either side of their edge and their errors are independent.
  double edge_spacing_px = 2.0;
  /// ... and wider where the rims and the outline would give more samples than this (a near
  /// camera): 2,000 place the tray to a few hundredths of a pixel, below what the pixel
  /// staircase of the edges leaves; the default tray at 1 m gives about 1,700.
  int max_edge_samples = 2000;
  /// A pixel shows the top face when its grey level is within this many robust standard
  /// deviations of the grey levels of the top face's pixels (never closer than one grey level).
  double grey_sigmas = 4.0;
  /// Rounds of the precise fit at most: each searches the edges afresh around the pose so far,
  /// then takes Gauss-Newton steps on them until a step moves no point of the tray by more than
  /// `step_tolerance_px` in the image. Rounds end once a round has moved the tray less than a
  /// tenth of a pixel (the same edges would be found again), with one more on every depth point.
  /// At least 2: the rounds on all points take the face's points by their lines of sight, which
  /// only a pose already fitted to the holes' webs can do.
  int iterations = 8;
  double step_tolerance_px = 0.01;
  /// Refusals, each as a share of what the tray should show: the part of the top face inside the
  /// image; the depth points on the face's plane (and later in the fit) of those the face would
  /// give with nothing in front of it and no dropout, which the dropout, the bands kept off the
  /// rims and what the parts hide bring down; the rim and outline samples that found their edge
  /// (about 60 % do on the default cell). The plane's share must lie below the erf(inlier_sigmas
  /// / sqrt 2) of the face's points its band holds under Gaussian noise (99.7 % at 3 sigma).
  double min_visible_fraction = 0.5;
  double min_plane_fraction = 0.25;
  double min_edge_fraction = 0.1;
  /// The outline must tell the hole grid's position from its neighbours one pitch away: the
  /// runner-up must score lower than the best by at least this share of what a shift by one
  /// pitch costs with the whole outline in view (the score counts top-face points inside the
  /// outline less those outside it, so a shift costs twice the points of a row or column of
  /// cells; with one side of the outline out of view, half of that).
  double min_outline_contrast = 0.25;

  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's) and
  /// `min_plane_fraction` lies below the share of the top face's points that the band of
  /// `inlier_sigmas` holds under Gaussian noise; else the first field that does not.
  yaml::FieldError Validate() const;
  /// The rule between fields alone (`min_plane_fraction` against the band's share), for a
  /// caller whose own field list has checked the ranges already.
  yaml::FieldError CheckTogether() const;
};

}  // namespace traytwin::perception
