// Scenes of objects with known descriptors for the place database's tests:
// a random object, the same object seen again, a scene of objects.
#pragma once

#include <random>
#include <vector>

#include "core/scene.h"

namespace placerec {

// A landmark-like object: n random SIFT-like descriptors at random positions.
SalientObject RandomObject(std::mt19937& rng, int n);

// The same object seen again: every descriptor value moved by at most +-3.
SalientObject Reobserve(const SalientObject& o, std::mt19937& rng);

// A 768x512 frame of these objects.
SceneDescription SceneOf(std::vector<SalientObject> objects);

}  // namespace placerec
