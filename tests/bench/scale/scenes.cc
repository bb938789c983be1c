#include "tests/bench/scale/scenes.h"

#include <cstdint>
#include <filesystem>
#include <utility>

#include "core/image_decode.h"
#include "tests/bench/bench_support.h"

namespace placerec::bench::scale {
namespace {

namespace fs = std::filesystem;

Result<Photo> DescribePhoto(const fs::path& path, Pipeline& pipeline, SiftExtractor& sift) {
  Result<cv::Mat> image = DecodeImage(ReadBytes(path), pipeline.options().limits);
  if (!image.ok()) return image.status();
  Result<SceneDescription> scene = DescribeSalientObjects(*image, pipeline);
  if (!scene.ok()) return scene.status();
  Result<SiftFeatures> features = sift.Extract(*image);
  if (!features.ok()) return features.status();
  Photo photo;
  photo.name = path.parent_path().parent_path().filename().string() + "/" + path.filename().string();
  photo.description = std::move(*scene);
  photo.full = features->descriptors;
  return photo;
}

// DescribePhoto, its error prefixed with the photo's path.
Result<Photo> DescribeNamedPhoto(const fs::path& path, Pipeline& pipeline, SiftExtractor& sift) {
  Result<Photo> photo = DescribePhoto(path, pipeline, sift);
  if (!photo.ok()) return Status(photo.status().code(), path.string() + ": " + photo.status().message());
  return photo;
}

// The same photo with every descriptor's 128 values permuted and the rows
// shuffled across objects (object sizes kept): the same shape as a matched
// query, but nothing in it should match anything stored.
void ShuffleRows(cv::Mat& m, Rng& rng) {
  for (int r = 0; r < m.rows; ++r) {
    float* row = m.ptr<float>(r);
    for (int c = m.cols - 1; c > 0; --c) std::swap(row[c], row[rng.Below(static_cast<std::uint32_t>(c + 1))]);
  }
}

SceneDescription Shuffled(const SceneDescription& in, Rng& rng) {
  SceneDescription out = in;
  std::vector<cv::Mat> rows;
  for (SalientObject& o : out.salient_objects) {
    o.descriptors = o.descriptors.clone();
    ShuffleRows(o.descriptors, rng);
    for (int r = 0; r < o.descriptors.rows; ++r) rows.push_back(o.descriptors.row(r).clone());
  }
  for (std::size_t k = rows.size(); k > 1; --k) std::swap(rows[k - 1], rows[rng.Below(static_cast<std::uint32_t>(k))]);
  std::size_t next = 0;
  for (SalientObject& o : out.salient_objects) {
    for (int r = 0; r < o.descriptors.rows; ++r) rows[next++].copyTo(o.descriptors.row(r));
  }
  return out;
}

cv::Mat ShuffledFull(const cv::Mat& full, Rng& rng) {
  cv::Mat m = full.clone();
  ShuffleRows(m, rng);
  for (int k = m.rows; k > 1; --k) {
    const int j = static_cast<int>(rng.Below(static_cast<std::uint32_t>(k)));
    if (j != k - 1) {
      cv::Mat tmp = m.row(k - 1).clone();
      m.row(j).copyTo(m.row(k - 1));
      tmp.copyTo(m.row(j));
    }
  }
  return m;
}

}  // namespace

Result<std::vector<Photo>> DescribeStrechaPhotos(const std::string& data, Pipeline& pipeline, SiftExtractor& sift) {
  std::vector<Photo> photos;
  for (const char* set : {"castle-P30", "Herz-Jesus-P25", "fountain-P11"}) {
    const std::vector<fs::path> paths = SortedJpegs(fs::path(data) / "strecha-768" / set / "images");
    if (paths.empty()) return NotFoundError(std::string("no images for ") + set + " under " + data);
    for (const fs::path& path : paths) {
      Result<Photo> photo = DescribeNamedPhoto(path, pipeline, sift);
      if (!photo.ok()) return photo.status();
      photos.push_back(std::move(*photo));
    }
  }
  return photos;
}

Result<QuerySet> MakeQueries(const BenchArgs& args, const std::vector<Photo>& photos, Pipeline& pipeline,
                             SiftExtractor& sift) {
  const int n_photos = static_cast<int>(photos.size());
  QuerySet q;
  const std::vector<fs::path> corridor = SortedJpegs(fs::path(args.data) / "corridor" / "query");
  if (corridor.empty()) return NotFoundError("no corridor query photos under " + args.data);
  for (int k = 0; k < args.queries; ++k) {
    // Spread over the photos; every photo is stored once the database holds >= 66 scenes.
    const int p = static_cast<int>((static_cast<long>(k) * n_photos) / args.queries + k) % n_photos;
    Rng rng(StreamSeed(args.seed, kQuerySeed, static_cast<std::uint64_t>(k)));
    q.matched_photo.push_back(p);
    q.matched.push_back(Perturb(photos[static_cast<std::size_t>(p)].description, args.noise, rng));
    Rng rng_full(StreamSeed(args.seed, kQuerySiftSeed, static_cast<std::uint64_t>(k)));
    cv::Mat full;
    AddNoise(photos[static_cast<std::size_t>(p)].full, args.noise, rng_full, full, CV_8U);
    q.matched_full.push_back(full);
    Rng rng_shuffle(StreamSeed(args.seed, kShuffleSeed, static_cast<std::uint64_t>(k)));
    q.shuffled.push_back(Shuffled(q.matched.back(), rng_shuffle));
    q.shuffled_full.push_back(ShuffledFull(photos[static_cast<std::size_t>(p)].full, rng_shuffle));
    const fs::path& cpath =
        corridor[static_cast<std::size_t>((static_cast<long>(k) * static_cast<long>(corridor.size())) / args.queries) %
                 corridor.size()];
    Result<Photo> c = DescribeNamedPhoto(cpath, pipeline, sift);
    if (!c.ok()) return c.status();
    q.corridor.push_back(std::move(c->description));
    q.corridor_full.push_back(c->full);
  }
  return q;
}

}  // namespace placerec::bench::scale
