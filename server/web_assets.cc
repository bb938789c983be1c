#include "server/web_assets.h"

#include <span>

namespace placerec::server {

// Defined in the generated web_assets_data.cc.
extern const WebAsset kWebAssets[];
extern const std::size_t kWebAssetCount;

const WebAsset* FindWebAsset(std::string_view path) {
  for (const WebAsset& asset : std::span(kWebAssets, kWebAssetCount)) {
    if (asset.path == path) return &asset;
  }
  return nullptr;
}

}  // namespace placerec::server
