#pragma once
/// How far a cylindrical part can lean in a round blind hole (shared by the simulator, which
/// places tilted parts, and perception, which bounds where a part's top can be).
///
/// A part leaning in a hole rests with its low corner on the floor and its leaning side at the
/// rim; it cannot lean further once its high corner touches the opposite wall:
///     2 * hole_radius - rim_gap = hole_depth * tan(t) + 2 * part_radius * cos(t).

namespace traytwin {

/// Largest lean (radians) of a part of `part_radius` in a hole of `hole_radius` and
/// `hole_depth`, its side `rim_gap` clear of the rim; 0 when it barely fits upright.
double MaxLean(double hole_radius, double hole_depth, double part_radius, double rim_gap = 0);

}  // namespace traytwin
