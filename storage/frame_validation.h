// The checks a frame passes before it is queued for the writer: everything
// that can be judged from the frame alone (the rest, such as a duplicate
// scene id or a landmark that is not stored, is judged by the database
// inside the frame's savepoint).
//
// Thread-compatible functions.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/place_types.h"
#include "core/status.h"
#include "storage/store.h"

namespace placerec::storage {

// Where each new index object's landmark is, read off Decision::landmark_of.
struct FrameLandmarks {
  std::vector<std::optional<LandmarkId>> of_object;  // per object of the scene: its landmark if an index object
  std::vector<LandmarkId> of_promoted;               // per Decision::promoted entry
};

// "(scene, index)", for messages.
std::string KeyText(const ObjectKey& key);
// INVALID_ARGUMENT "frame of scene N: what".
Status InvalidFrame(const StoredScene& scene, const std::string& what);

// INVALID_ARGUMENT with what is wrong, else where the landmarks are.
// A decision must be one that ForEachDecision can give back exactly:
// index_object has one flag per object; landmark_of holds exactly one
// entry per index object of the scene and one per promoted object, the
// promoted ones in the order of Decision::promoted; promoted objects and
// loops' scenes are earlier scenes.
Result<FrameLandmarks> ValidateFrame(const FrameRecord& frame);

}  // namespace placerec::storage
