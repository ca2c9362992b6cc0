#include "sim/mjcf_export.h"

#include <utility>

#include "sim/cell.h"
#include "sim/mjcf_builder.h"
#include "sim/mujoco_runtime.h"

namespace traytwin::sim {

StockMjcf ExportStockMjcf(Scene scene) {
  Cell cell(std::move(scene));
  StockMjcf result;
  result.settle = cell.Settle();
  MjcfOptions options;
  options.stock_mujoco = true;
  for (int k = 0; k < cell.num_parts(); ++k) result.part_poses.push_back(cell.PartPose(k));
  options.part_poses = result.part_poses;
  result.xml = BuildMjcf(cell.scene(), cell.layout(), cell.part_geometry(), options);
  // compiling proves the file loads before anyone writes it
  const ModelPtr m = LoadModelFromXml(result.xml);
  result.nbody = m->nbody;
  result.ngeom = m->ngeom;
  result.nkey = m->nkey;
  return result;
}

}  // namespace traytwin::sim
