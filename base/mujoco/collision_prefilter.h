// A bounding-box test in front of MuJoCo 2.2's general convex narrow phase.
//
// MuJoCo 2.2 tests an explicit <pair> (collision="predefined") or a broadphase candidate only
// against the two geoms' bounding spheres before its narrow phase; for primitive pairs without a
// closed-form collider (cylinder-box, cylinder-cylinder, anything with an ellipsoid, ...) that
// narrow phase is libccd's MPR (mjc_Convex). A large geom's bounding sphere overlaps almost
// everything near it (the paper arm's 1 m base box: radius 0.87 m), so MPR runs on pairs that are
// far apart. The prefilter wraps those mjCOLLISIONFUNC entries (MuJoCo documents the table as
// replaceable) with a separating-axis test of the two geoms' oriented bounding boxes, the test
// MuJoCo 2.3 itself added to its midphase: a pair whose boxes are separated (by more than twice
// the contact margin) cannot touch, MPR would find no contact, and it is skipped. Every other
// call goes to MuJoCo's own function with the same arguments, so the contacts are exactly
// MuJoCo's. InitMujoco() turns it on; it is process-wide, like every mjCOLLISIONFUNC entry.
#pragma once

#include <mujoco/mujoco.h>

namespace armenv {

// (on) => the prefilter installed in (on) or removed from (off) MuJoCo's collision table; off
// restores MuJoCo's own entries exactly. Process-global: call it only while no other thread is
// inside MuJoCo. Closed-form colliders (box-box, capsule-capsule, planes, ...) and meshes and
// height fields are never wrapped.
void SetCollisionPrefilter(bool on);

// () => whether the prefilter is installed now
[[nodiscard]] bool CollisionPrefilterOn();

// (model, data with geom_xpos/geom_xmat current, geoms, margin) => true when the oriented
// bounding boxes of the two primitive geoms (box: its size; cylinder r, r, h; capsule r, r, h+r;
// ellipsoid its radii; sphere r) are farther apart along one of the six face normals than twice
// the margin plus a rounding allowance; false when they may overlap, or when either geom is not
// one of those primitives. A true answer proves the geoms do not touch within the margin.
[[nodiscard]] bool GeomBoxesSeparated(const mjModel* m, const mjData* d, int g1, int g2,
                                      mjtNum margin);

}  // namespace armenv
