#include "sim/pick.h"

// The names and meanings of a pick's failures, as results.json and the report give them.

namespace traytwin::sim {

const char* FailureName(PickFailure f) {
  switch (f) {
    case PickFailure::kNone:
      return "none";
    case PickFailure::kNoGrasp:
      return "no_grasp";
    case PickFailure::kUnreachable:
      return "unreachable";
    case PickFailure::kJawOnPart:
      return "jaw_on_part";
    case PickFailure::kJawOnTray:
      return "jaw_on_tray";
    case PickFailure::kJawOnNeighbour:
      return "jaw_on_neighbour";
    case PickFailure::kMissed:
      return "missed";
    case PickFailure::kSlipped:
      return "slipped";
    case PickFailure::kDropped:
      return "dropped";
    case PickFailure::kNeighbourKnockedOut:
      return "neighbour_knocked_out";
    case PickFailure::kSimulationError:
      return "simulation_error";
  }
  return "unknown";
}

const char* FailureMeaning(PickFailure f) {
  switch (f) {
    case PickFailure::kNone:
      return "the pick succeeded";
    case PickFailure::kNoGrasp:
      return "perception gave no grasp for the part (its status says why)";
    case PickFailure::kUnreachable:
      return "a waypoint of the pick is outside the arm's workspace or joint limits";
    case PickFailure::kJawOnPart:
      return "a pad landed on the part while descending";
    case PickFailure::kJawOnTray:
      return "a pad landed on the tray while descending";
    case PickFailure::kJawOnNeighbour:
      return "a pad landed on a neighbouring part while descending";
    case PickFailure::kMissed:
      return "the jaws closed with no part between them";
    case PickFailure::kSlipped:
      return "the part stayed in its hole or slid in the pads";
    case PickFailure::kDropped:
      return "the part came out of its hole and fell during the lift or hold";
    case PickFailure::kNeighbourKnockedOut:
      return "the pick pushed a neighbouring part out of its hole";
    case PickFailure::kSimulationError:
      return "MuJoCo failed during the pick; the cell is left as it was before it";
  }
  return "";
}

}  // namespace traytwin::sim
