// placerec-bench-storage: what the SQLite store costs. Commit latency and
// frames per transaction under a burst of writers (synchronous FULL and
// NORMAL), the time to rebuild the index from the file at growing sizes
// (SQLite read and decode against Restore into the place database), and
// the bytes a stored scene takes on disk.
//
//   PLACEREC_DATA=/work/shared/data build/bin/placerec-bench-storage
//   build/bin/placerec-bench-storage --sizes 10000,100000 --dir /work/tmp --csv storage.csv
//
// Scenes are the 66 Strecha photos' pipeline output (default options),
// perturbed so that every scene is distinct (bench_support.h: descriptor
// values +-noise, 10% of the objects dropped, keypoints jittered 2 px):
// about 10 salient objects and 600 descriptors a scene, as the real
// pipeline gives. Decisions mix what castle-P30 gave through Decide (442
// objects: 290 index objects, 86 landmarks): two objects in three are
// index objects, one in six founds a landmark, the other index objects join
// a landmark of an earlier scene of the same photo; --all-founders makes
// every object found its own (the most work for Restore: each is inserted
// into the range tree with its sketch). One scene in ten closes a loop (3
// object pairs) with that earlier scene. No thumbnails.
//
// Burst: --burst-threads threads each write --burst-frames frames as fast
// as they can into a fresh file; the latency is WriteFrame's (queue wait
// and commit: what a robot waits for). Then one thread alone, so that every
// commit holds one frame.
//
// Rebuild: one file is filled (synchronous NORMAL, up to 256 frames a
// transaction, --fill-threads writers) through each size in turn; at each
// size the store is closed and reopened (quick_check timed), then read
// twice: once by ForEachDecision alone (the SQLite rows read and decoded,
// the descriptors left in the descriptor file's mapping, as a rebuild reads
// them; freed as it goes), once by RebuildIndex into an empty place
// database. Restore's share is their difference. Beside it, what copying
// the index's size into fresh memory once costs on this machine (into a
// fresh DescriptorArena, after the rebuilt index is freed): what a rebuild
// that copied its descriptors could not go below.
// The files (the database and its -descriptors) live under --dir (a new
// temporary folder by default) and are deleted at the end unless --keep.
// The page cache is warm (the files were just written).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/image_decode.h"
#include "core/places/descriptor_arena.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "storage/store.h"
#include "tests/bench/bench_support.h"

namespace placerec {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kRobots = 50;
constexpr double kSecondsPerScene = 10.0;
constexpr int kLoopEvery = 10;
constexpr std::uint64_t kSceneStream = 11;

struct BenchArgs {
  std::string data;
  std::vector<int> sizes = {10000, 100000};
  int burst_threads = 8;
  int burst_frames = 50;
  int fill_threads = 8;
  int noise = 6;
  bool all_founders = false;
  std::uint64_t seed = 4242;
  std::string dir;
  bool keep = false;
  std::string csv;
};

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }
double Mb(double bytes) { return bytes / 1e6; }

// A store's files: the database and its descriptor file (the -wal is gone once it closes).
void RemoveStore(const fs::path& path) {
  std::error_code ignored;
  fs::remove(path, ignored);
  fs::remove(path.string() + "-descriptors", ignored);
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t k = std::min(values.size() - 1, static_cast<std::size_t>(q * static_cast<double>(values.size())));
  return values[k];
}

std::int64_t FileBytes(const fs::path& path) {
  std::error_code error;
  const std::uintmax_t n = fs::file_size(path, error);
  return error ? 0 : static_cast<std::int64_t>(n);
}

// ---------------------------------------------------------------- scenes

// The scenes every run draws from: scene i is photo i mod 66, perturbed
// with its own seed; the same i always gives the same scene.
class SceneMaker {
 public:
  SceneMaker(std::vector<SceneDescription> photos, int noise, std::uint64_t seed)
      : photos_(std::move(photos)), noise_(noise), seed_(seed) {}

  int photos() const { return static_cast<int>(photos_.size()); }

  StoredScene Scene(std::int64_t id) const {
    const std::int64_t i = id - 1;
    bench::Rng rng(bench::StreamSeed(seed_, kSceneStream, static_cast<std::uint64_t>(i)));
    const SceneDescription perturbed = bench::Perturb(photos_[static_cast<std::size_t>(i % photos())], noise_, rng);
    StoredScene scene = ToStoredScene(perturbed, Robot(id), Time(id));
    scene.id = SceneId{id};
    return scene;
  }
  static RobotId Robot(std::int64_t id) { return RobotId{"bench-" + std::to_string((id - 1) % kRobots)}; }
  static double Time(std::int64_t id) { return static_cast<double>(id - 1) * kSecondsPerScene; }

 private:
  std::vector<SceneDescription> photos_;
  int noise_;
  std::uint64_t seed_;
};

// An earlier scene of the same photo, already committed (0: none).
struct Earlier {
  std::int64_t id = 0;
  int objects = 0;
};

// Object k is an index object unless k % 3 == 2 and founds a landmark when
// k % 6 == 0 (or when there is no earlier scene to join); the others join
// the earlier scene's landmark founded by its object 6 * (k / 6), or 0.
// With all_founders every object founds its own.
Decision BenchDecision(StoredScene scene, const Earlier& earlier, bool closes_loop, bool all_founders) {
  Decision d;
  const int n = static_cast<int>(scene.objects.size());
  d.index_object.assign(static_cast<std::size_t>(n), false);
  for (int k = 0; k < n; ++k) {
    if (!all_founders && k % 3 == 2) continue;
    d.index_object[static_cast<std::size_t>(k)] = true;
    const ObjectKey key{scene.id, k};
    if (all_founders || k % 6 == 0 || earlier.objects == 0) {
      d.landmark_of.emplace_back(key, key);
    } else {
      const int founder = 6 * (k / 6) < earlier.objects ? 6 * (k / 6) : 0;
      d.landmark_of.emplace_back(key, LandmarkId{SceneId{earlier.id}, founder});
    }
  }
  const std::int64_t loop_to = closes_loop ? earlier.id : 0;
  const int pairs = std::min({3, n, earlier.objects});
  if (loop_to > 0 && pairs > 0) {
    Loop loop{SceneId{loop_to}, SceneMaker::Robot(loop_to), SceneMaker::Time(loop_to), 0.4, {}, 42};
    for (int k = 0; k < pairs; ++k) loop.pairs.push_back(ObjectPair{k, k, 12 - 3 * k});
    d.loops.push_back(std::move(loop));
  }
  d.scene = std::move(scene);
  return d;
}

// ---------------------------------------------------------------- writers

struct WriterStats {
  std::vector<double> latency_ms;
  std::vector<int> group;
  std::int64_t failed = 0;
};

// `threads` writers; writer w writes ids first + w, first + w + threads, ...
// below `end`, one at a time (each waits for its commit). A scene's earlier
// scene is the same writer's scene of the same photo 66 x threads ids
// before (already committed); one scene in kLoopEvery closes a loop with it.
WriterStats WriteScenes(Store& store, const SceneMaker& maker, std::int64_t first, std::int64_t end, int threads,
                        bool all_founders) {
  std::vector<WriterStats> per(static_cast<std::size_t>(threads));
  std::vector<int> objects(static_cast<std::size_t>(end + 1), 0);  // each id is written by one writer only
  const std::int64_t back = static_cast<std::int64_t>(maker.photos()) * threads;
  std::vector<std::thread> writers;
  for (int w = 0; w < threads; ++w) {
    writers.emplace_back([&, w] {
      WriterStats& mine = per[static_cast<std::size_t>(w)];
      for (std::int64_t id = first + w; id < end; id += threads) {
        StoredScene scene = maker.Scene(id);
        objects[static_cast<std::size_t>(id)] = static_cast<int>(scene.objects.size());
        const std::int64_t m = id - back;
        const Earlier earlier = m >= first ? Earlier{m, objects[static_cast<std::size_t>(m)]} : Earlier{};
        Decision d = BenchDecision(std::move(scene), earlier, id % kLoopEvery == 0, all_founders);
        const auto start = Clock::now();
        Result<FrameWritten> written = store.WriteFrame(FrameRecord{std::move(d), 1.7e9, {}});
        const double ms = Seconds(start, Clock::now()) * 1e3;
        if (!written.ok()) {
          if (mine.failed++ == 0) {
            std::fprintf(stderr, "write %lld: %s\n", static_cast<long long>(id), written.status().ToString().c_str());
          }
          continue;
        }
        mine.latency_ms.push_back(ms);
        mine.group.push_back(written->frames_in_transaction);
      }
    });
  }
  for (std::thread& t : writers) t.join();
  WriterStats all;
  for (const WriterStats& s : per) {
    all.latency_ms.insert(all.latency_ms.end(), s.latency_ms.begin(), s.latency_ms.end());
    all.group.insert(all.group.end(), s.group.begin(), s.group.end());
    all.failed += s.failed;
  }
  return all;
}

// ---------------------------------------------------------------- burst

struct BurstRow {
  std::string sync;
  int threads = 0;
  int frames = 0;
  double median_ms = 0, p99_ms = 0, mean_group = 0, frames_per_s = 0;
  int max_group = 0;
  std::int64_t failed = 0;
};

BurstRow Burst(const SceneMaker& maker, const fs::path& dir, SyncMode sync, int threads, int frames_per_thread,
               bool all_founders) {
  const fs::path path = dir / "burst.db";
  RemoveStore(path);
  SqliteStoreOptions options;
  options.path = path.string();
  options.sync = sync;
  BurstRow row;
  row.sync = sync == SyncMode::kFull ? "FULL" : "NORMAL";
  row.threads = threads;
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(options);
  if (!store.ok()) {
    std::fprintf(stderr, "burst: %s\n", store.status().ToString().c_str());
    row.failed = 1;
    return row;
  }
  // Earlier scenes for the loops to point at, written before the clock starts.
  const std::int64_t warm = static_cast<std::int64_t>(maker.photos()) * threads;
  (void)WriteScenes(**store, maker, 1, 1 + warm, threads, all_founders);
  const auto start = Clock::now();
  const WriterStats s =
      WriteScenes(**store, maker, 1 + warm, 1 + warm + threads * frames_per_thread, threads, all_founders);
  const double seconds = Seconds(start, Clock::now());
  row.frames = static_cast<int>(s.latency_ms.size());
  row.median_ms = bench::Median(s.latency_ms);
  row.p99_ms = Percentile(s.latency_ms, 0.99);
  double total = 0;
  for (int g : s.group) {
    total += g;
    row.max_group = std::max(row.max_group, g);
  }
  row.mean_group = s.group.empty() ? 0 : total / static_cast<double>(s.group.size());
  row.frames_per_s = static_cast<double>(row.frames) / seconds;
  row.failed = s.failed;
  store->reset();
  RemoveStore(path);
  return row;
}

// ---------------------------------------------------------------- rebuild

struct RebuildRow {
  int scenes = 0;
  std::int64_t file_bytes = 0;
  double fill_s = 0, open_s = 0, read_s = 0, rebuild_s = 0, first_touch_s = 0, counts_ms = 0;
  double rebuild_buckets_s = 0;  // the same rebuild with the sketch buckets inside the window (SketchSearch::kBuckets)
  std::int64_t descriptors = 0;
  std::size_t memory_bytes = 0;
};

// Copies `bytes` into a fresh DescriptorArena, 1 MB at a time, as Restore
// copies descriptors: what fresh memory costs here, with huge pages.
double FirstTouchSeconds(std::size_t bytes) {
  const cv::Mat block(8192, 128, CV_8U, cv::Scalar(1));
  const auto start = Clock::now();
  DescriptorArena arena(DescriptorArenaOptions{});
  for (std::size_t copied = 0; copied < bytes; copied += block.total()) arena.Copy(block);
  return Seconds(start, Clock::now());
}

Result<RebuildRow> MeasureRebuild(const SqliteStoreOptions& options, int scenes) {
  RebuildRow row;
  row.scenes = scenes;
  row.file_bytes = FileBytes(options.path) + FileBytes(options.path + "-descriptors");
  auto start = Clock::now();
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(options);
  if (!store.ok()) return store.status();
  row.open_s = Seconds(start, Clock::now());

  start = Clock::now();
  Result<StoreCounts> counts = (*store)->Counts();
  if (!counts.ok()) return counts.status();
  row.counts_ms = Seconds(start, Clock::now()) * 1e3;
  row.descriptors = counts->descriptors;

  start = Clock::now();
  std::int64_t read = 0;
  Status s = (*store)->ForEachDecision(
      [&](Decision&& d) {
        read += static_cast<std::int64_t>(d.scene.objects.size());
        return Status::Ok();
      },
      [](ExternalDescriptorMemory) {});  // as the rebuild reads: descriptors left in the mapping
  if (!s.ok()) return s;
  row.read_s = Seconds(start, Clock::now());

  {
    PlaceDatabase database(PlaceDatabaseOptions{});
    Result<RebuildReport> report = RebuildIndex(**store, database);
    if (!report.ok()) return report.status();
    row.rebuild_s = report->seconds;
    row.memory_bytes = database.stats().memory_bytes;
    if (read != report->objects) return InternalError("the two passes read different objects");
  }
  {
    PlaceDatabaseOptions buckets;
    buckets.index.search = SketchSearch::kBuckets;
    PlaceDatabase database(buckets);
    Result<RebuildReport> report = RebuildIndex(**store, database);
    if (!report.ok()) return report.status();
    row.rebuild_buckets_s = report->seconds;
  }
  row.first_touch_s = FirstTouchSeconds(row.memory_bytes);
  return row;
}

int Run(const BenchArgs& args) {
  const auto start = Clock::now();
  std::vector<SceneDescription> photos;
  Pipeline pipeline{PipelineOptions{}};
  for (const char* set : {"castle-P30", "Herz-Jesus-P25", "fountain-P11"}) {
    for (const fs::path& path : bench::SortedJpegs(fs::path(args.data) / "strecha-768" / set / "images")) {
      Result<cv::Mat> image = DecodeImage(bench::ReadBytes(path), pipeline.options().limits);
      Result<SceneDescription> scene =
          image.ok() ? bench::DescribeSalientObjects(*image, pipeline) : Result<SceneDescription>(image.status());
      if (!scene.ok()) {
        std::fprintf(stderr, "%s: %s\n", path.c_str(), scene.status().ToString().c_str());
        return 1;
      }
      photos.push_back(std::move(*scene));
    }
  }
  if (photos.empty()) {
    std::fprintf(stderr, "no photos under %s/strecha-768\n", args.data.c_str());
    return 1;
  }
  double objects = 0, descriptors = 0;
  for (const SceneDescription& p : photos) {
    objects += static_cast<double>(p.salient_objects.size());
    descriptors += bench::ObjectDescriptors(p);
  }
  std::fprintf(stderr, "described %zu photos in %.1f s: %.1f objects, %.0f descriptors a photo (means)\n",
               photos.size(), Seconds(start, Clock::now()), objects / photos.size(), descriptors / photos.size());
  const SceneMaker maker(std::move(photos), args.noise, args.seed);

  fs::path dir = args.dir;
  bool made_dir = false;
  if (dir.empty()) {
    std::string pattern = (fs::temp_directory_path() / "placerec-bench-storage-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      std::fprintf(stderr, "cannot make a temporary folder\n");
      return 1;
    }
    dir = pattern;
    made_dir = true;
  }
  fs::create_directories(dir);

  std::vector<BurstRow> bursts;
  for (SyncMode sync : {SyncMode::kFull, SyncMode::kNormal}) {
    bursts.push_back(Burst(maker, dir, sync, args.burst_threads, args.burst_frames, args.all_founders));
    bursts.push_back(Burst(maker, dir, sync, 1, args.burst_frames, args.all_founders));
    std::fprintf(stderr, "burst %s done\n", bursts.back().sync.c_str());
  }

  std::vector<RebuildRow> rebuilds;
  std::vector<int> sizes = args.sizes;
  std::sort(sizes.begin(), sizes.end());
  SqliteStoreOptions fill;
  fill.path = (dir / "rebuild.db").string();
  fill.sync = SyncMode::kNormal;
  fill.max_frames_per_transaction = 256;
  RemoveStore(fill.path);
  int filled = 0;
  double fill_s = 0;
  for (int size : sizes) {
    {
      Result<std::unique_ptr<Store>> store = OpenSqliteStore(fill);
      if (!store.ok()) {
        std::fprintf(stderr, "fill: %s\n", store.status().ToString().c_str());
        return 1;
      }
      const auto t = Clock::now();
      const WriterStats s = WriteScenes(**store, maker, filled + 1, size + 1, args.fill_threads, args.all_founders);
      if (s.failed > 0) return 1;
      store->reset();  // the close checkpoints the WAL into the file
      fill_s += Seconds(t, Clock::now());
      filled = size;
    }
    std::fprintf(stderr, "filled %d scenes in %.1f s\n", size, fill_s);
    SqliteStoreOptions measure = fill;
    Result<RebuildRow> row = MeasureRebuild(measure, size);
    if (!row.ok()) {
      std::fprintf(stderr, "rebuild at %d: %s\n", size, row.status().ToString().c_str());
      return 1;
    }
    row->fill_s = fill_s;
    rebuilds.push_back(*row);
    std::fprintf(stderr, "rebuilt %d scenes in %.2f s (read %.2f s; with the sketch buckets %.2f s)\n", size,
                 row->rebuild_s, row->read_s, row->rebuild_buckets_s);
  }

  std::printf("\nplacerec-bench-storage: %d photos perturbed (noise +-%d, seed %llu), %.1f objects, %.0f descriptors a "
              "scene; %s\n",
              maker.photos(), args.noise, static_cast<unsigned long long>(args.seed), objects / maker.photos(),
              descriptors / maker.photos(),
              args.all_founders ? "every object founds a landmark" : "castle-like decisions (1 object in 6 founds a landmark)");
  std::printf("\nburst: WriteFrame latency (queue wait + commit), frames per transaction\n");
  std::printf("%-7s %8s %7s | %9s %9s | %9s %9s | %9s\n", "sync", "threads", "frames", "median-ms", "p99-ms",
              "txn-mean", "txn-max", "frames/s");
  for (const BurstRow& b : bursts) {
    std::printf("%-7s %8d %7d | %9.2f %9.2f | %9.1f %9d | %9.0f%s\n", b.sync.c_str(), b.threads, b.frames, b.median_ms,
                b.p99_ms, b.mean_group, b.max_group, b.frames_per_s, b.failed > 0 ? "  (failures!)" : "");
  }
  std::printf("\nrebuild (warm page cache): open = OpenSqliteStore with quick_check; read = ForEachDecision alone "
              "(SQLite rows, descriptors mapped); rebuild = RebuildIndex; restore = rebuild - read\n");
  std::printf("%8s | %9s %9s | %7s %7s %7s %7s | %9s %10s | %9s %6s\n", "scenes", "file-MB", "B/scene", "open-s",
              "read-s", "rebld-s", "restr-s", "index-GB", "touch-s", "counts-ms", "fill-s");
  for (const RebuildRow& r : rebuilds) {
    std::printf("%8d | %9.1f %9.0f | %7.2f %7.2f %7.2f %7.2f | %9.2f %10.2f | %9.1f %6.0f\n", r.scenes,
                Mb(static_cast<double>(r.file_bytes)), static_cast<double>(r.file_bytes) / r.scenes, r.open_s,
                r.read_s, r.rebuild_s, r.rebuild_s - r.read_s, static_cast<double>(r.memory_bytes) / 1e9,
                r.first_touch_s, r.counts_ms, r.fill_s);
  }
  std::printf("  file-MB = the database and its -descriptors file; index-GB = PlaceDatabase::stats().memory_bytes; "
              "touch-s = copying that many bytes into a fresh DescriptorArena once (the floor of a rebuild that copies)\n");
  std::printf("\nwall time %.1f s\n", Seconds(start, Clock::now()));

  if (!args.csv.empty()) {
    std::ofstream out(args.csv);
    out << "kind,sync,threads,frames,median_ms,p99_ms,txn_mean,txn_max,frames_per_s,scenes,file_bytes,"
           "bytes_per_scene,open_s,read_s,rebuild_s,restore_s,index_bytes,first_touch_s,counts_ms,fill_s\n";
    for (const BurstRow& b : bursts) {
      out << "burst," << b.sync << ',' << b.threads << ',' << b.frames << ',' << b.median_ms << ',' << b.p99_ms << ','
          << b.mean_group << ',' << b.max_group << ',' << b.frames_per_s << ",,,,,,,,,,,\n";
    }
    for (const RebuildRow& r : rebuilds) {
      out << "rebuild,NORMAL,,,,,,,," << r.scenes << ',' << r.file_bytes << ','
          << static_cast<double>(r.file_bytes) / r.scenes << ',' << r.open_s << ',' << r.read_s << ',' << r.rebuild_s
          << ',' << r.rebuild_s - r.read_s << ',' << r.memory_bytes << ',' << r.first_touch_s << ',' << r.counts_ms
          << ',' << r.fill_s << '\n';
    }
    if (!out) {
      std::fprintf(stderr, "could not write %s\n", args.csv.c_str());
      return 1;
    }
  }
  if (!args.keep) {
    RemoveStore(fill.path);
    std::error_code ignored;
    if (made_dir) fs::remove_all(dir, ignored);
  } else {
    std::printf("kept %s\n", fill.path.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace placerec

int main(int argc, char** argv) {
  placerec::BenchArgs args;
  args.data = placerec::bench::DefaultDataDir();
  CLI::App app{"Commit latency, group commit, rebuild time and bytes per scene of the SQLite store"};
  app.add_option("--data", args.data, "shared data folder (default $PLACEREC_DATA or ../shared/data)");
  app.add_option("--sizes", args.sizes, "stored scenes at which the rebuild is measured (one file grown)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--burst-threads", args.burst_threads, "writer threads of the burst")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--burst-frames", args.burst_frames, "frames each burst writer writes")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--fill-threads", args.fill_threads, "writer threads filling the rebuild file")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--noise", args.noise, "descriptor noise: uniform integer in [-noise, noise]")
      ->check(CLI::Range(0, 128))
      ->capture_default_str();
  app.add_option("--seed", args.seed, "random seed")->capture_default_str();
  app.add_flag("--all-founders", args.all_founders, "every object founds its own landmark (Restore's worst case)");
  app.add_option("--dir", args.dir, "folder for the database files (default: a new temporary folder)");
  app.add_flag("--keep", args.keep, "keep the rebuild database instead of deleting it");
  app.add_option("--csv", args.csv, "write the rows to this CSV file");
  CLI11_PARSE(app, argc, argv);
  for (int n : args.sizes) {
    if (n < 1) {
      std::fprintf(stderr, "sizes must be positive\n");
      return 2;
    }
  }
  return placerec::Run(args);
}
