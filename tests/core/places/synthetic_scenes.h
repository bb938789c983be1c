// Scenes of objects with known descriptors for the place database's tests:
// a random object, the same object seen again, a scene of objects.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "core/places/place_database.h"
#include "core/scene.h"

namespace placerec {

// A landmark-like object: n random SIFT-like descriptors at random positions.
SalientObject RandomObject(std::mt19937& rng, int n);

// The same object seen again: every descriptor value moved by at most +-3.
SalientObject Reobserve(const SalientObject& o, std::mt19937& rng);

// A 768x512 frame of these objects.
SceneDescription SceneOf(std::vector<SalientObject> objects);

// A view of a place: its objects [first, first + count) re-observed.
SceneDescription ViewOf(const std::vector<SalientObject>& place, int first, int count, std::mt19937& rng);

// Decide and Apply, a test failure when Decide refuses.
Decision DecideAndApply(PlaceDatabase& db, const SceneDescription& scene, const std::string& robot, double t);

// The default options without rehearsal: views of one place that share 7
// of their 8 objects are as close as a robot standing still, and tests of
// the other steps store every frame.
PlaceDatabaseOptions StoringEveryFrame();

}  // namespace placerec
