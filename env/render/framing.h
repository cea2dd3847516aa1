// Where to put a camera so that it frames the arm: bounding boxes of the visible geoms, and the
// free-camera placement that fits a box into the view. No OpenGL here.
#pragma once

#include <mujoco/mujoco.h>

#include <array>

namespace armenv::render {

// an axis-aligned box in the world frame, m
struct Box {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{0, 0, 0};
};

// (model, data after mj_kinematics, geom groups to count (mjNGROUP) or nullptr for all) => a box
// enclosing every counted non-plane, non-transparent geom at this pose (centre ± geom_rbound).
// Falls back to the model's statistic (stat.center ± stat.extent) when no geom counts.
Box PoseBounds(const mjModel* m, const mjData* d, const mjtByte* geom_groups);

// (model, data, lowest height to keep, m) => a box enclosing everything the bodies attached to
// the world can reach whatever their joint positions: around each root body's origin, the longest
// chain of body offsets (plus slide travel) down to a geom, plus that geom's offset and radius;
// the box is cut below `floor_z`. A pose-independent framing, for videos where the arm moves.
// Free-floating bodies are not bounded by a chain, so a model with a free joint gets PoseBounds.
Box ReachBounds(const mjModel* m, const mjData* d, double floor_z);

// the placement of MuJoCo's free camera (the mjvCamera fields)
struct FreeView {
  std::array<double, 3> lookat{0, 0, 0};  // world frame, m
  double distance = 1;                    // m
  double azimuth = 0;                     // degrees
  double elevation = 0;                   // degrees
};

// (box, vertical field of view in degrees, width / height, view angles in degrees, margin factor
// >= 1) => a free camera looking at the box centre, as close as it can be with all eight corners
// inside both the vertical and the horizontal field of view (times `margin`).
FreeView FitBox(const Box& box, double fovy_deg, double aspect, double azimuth_deg,
                double elevation_deg, double margin);

}  // namespace armenv::render
