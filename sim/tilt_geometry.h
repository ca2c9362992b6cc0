#pragma once
/// Where a part rests in a round hole, upright or tilted on a seat, and how far the hole lets
/// it lean. Pure geometry in the hole frame H: origin at the centre of the hole's top edge,
/// z up; the floor is at z = -depth.
///
/// A part leaning in a hole pivots on the low corner of its bottom face. Below atan(d/L) its
/// weight rights it, so a tilt needs something under the high side of the bottom face. The
/// twin models it as a wedge-shaped seat (a burr, a chip, a deformed floor) whose top plane
/// holds the bottom face at the drawn tilt. The part is placed with its low corner on the
/// floor and its leaning side just clear of the rim, where it would slide to; the largest
/// tilt the hole allows is the one at which the high corner then touches the opposite wall:
///     hole_diameter = gap + depth * tan(t) + part_diameter * cos(t).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/part_dims.h"

namespace traytwin::sim {

struct HoleGeometry {
  double radius = 0;  ///< radius of the hole (inscribed in the collision walls)
  double depth = 0;   ///< from the top surface to the floor
};

/// World height of the lowest point of a part's bounding cylinder at pose X_WP.
double LowestPointZ(const Eigen::Isometry3d& X_WP, const PartDims& part);

/// Clearance kept between the leaning side and the rim when a tilted part is placed.
inline constexpr double kRimGap = 3e-4;

/// Largest tilt (radians) at which the part still fits the hole; 0 when it barely fits upright.
double MaxTilt(const HoleGeometry& hole, const PartDims& part);

/// A wedge seat: a box whose top face holds the bottom of a tilted part.
struct Seat {
  Eigen::Isometry3d X_HS = Eigen::Isometry3d::Identity();  ///< box centre and axes in H
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();
};

struct PartRest {
  /// Part frame (centre of the axis, z toward the top) in H.
  Eigen::Isometry3d X_HP = Eigen::Isometry3d::Identity();
  bool has_seat = false;
  Seat seat;
};

/// An upright part standing on the floor, its axis offset by `offset` (x, y in H) from the
/// hole centre and turned by `spin` about its axis.
PartRest UprightRest(const HoleGeometry& hole, const PartDims& part, const Eigen::Vector2d& offset,
                     double spin);

/// A part leaning by `tilt` toward `azimuth` (angle of the lean direction about z in H, from
/// H's x axis), turned by `spin` about its own axis, on a seat. Requires
/// 0 < tilt <= MaxTilt(hole, part).
PartRest TiltedRest(const HoleGeometry& hole, const PartDims& part, double tilt, double azimuth,
                    double spin);

/// Angle between a part's axis and the hole's z axis.
double TiltOf(const Eigen::Isometry3d& X_HP);

}  // namespace traytwin::sim
