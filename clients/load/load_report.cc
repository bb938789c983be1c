#include "clients/load/load_report.h"

#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "clients/json_writer.h"

namespace placerec::cli::load {
namespace {

double AcceptedPerSecond(const LoadResult& r) {
  return r.elapsed_s > 0 ? static_cast<double>(r.total.accepted) / r.elapsed_s : 0.0;
}

std::string Mode(const LoadOptions& o) {
  std::string mode = o.unary ? "unary SubmitImage" : "StreamFrames";
  if (o.open_loop()) {
    char rate[64];
    std::snprintf(rate, sizeof rate, ", open loop at %.3g frames/s per robot", o.rate);
    mode += rate;
  } else {
    mode += ", closed loop";
  }
  if (!o.unary) {
    const int window = o.effective_window();
    mode += window > 0 ? ", window " + std::to_string(window) : ", no window";
  }
  return mode;
}

std::string Counts(const std::map<std::string, long>& counts) {
  if (counts.empty()) return "none";
  std::string text;
  for (const auto& [code, n] : counts) {
    if (!text.empty()) text += ", ";
    text.append(code).append(" ").append(std::to_string(n));
  }
  return text;
}

void WriteCounts(JsonWriter& json, const std::map<std::string, long>& counts) {
  json.BeginObject();
  for (const auto& [code, n] : counts) json.Key(code).Integer(n);
  json.EndObject();
}

void WriteServer(JsonWriter& json, const placerec::v1::GetStatsResponse& s) {
  json.BeginObject();
  json.Key("scenes").Integer(s.scenes()).Key("rehearsed_frames").Integer(s.rehearsed_frames());
  json.Key("loops").Integer(s.loops());
  json.Key("queued_frames").Integer(s.queued_frames()).Key("worker_threads").Integer(s.worker_threads());
  json.Key("index_memory_bytes").Integer(s.index_memory_bytes());
  json.Key("database_bytes").Integer(s.database_bytes());
  json.EndObject();
}

}  // namespace

void PrintText(const LoadResult& r) {
  const RobotTally& t = r.total;
  const LatencySummary latency = Summarize(t.latency_ms);
  std::printf("placerec-load: %d robots, %s, %ld images, %.1f s\n", r.options.robots, Mode(r.options).c_str(),
              r.images, r.elapsed_s);
  std::printf("  frames: due %ld, sent %ld, accepted %ld (%.2f/s)\n", t.due, t.sent, t.accepted,
              AcceptedPerSecond(r));
  std::printf("  latency of accepted frames (ms): p50 %.1f, p95 %.1f, p99 %.1f, max %.1f\n", latency.p50,
              latency.p95, latency.p99, latency.max);
  std::printf("  answers: %s; unanswered %ld\n", Counts(t.answers).c_str(), t.unanswered);
  std::printf("  dropped at the client (never sent): flow control %ld, window %ld, busy %ld\n",
              t.dropped_flow_control, t.dropped_window, t.dropped_busy);
  std::printf("  stream errors: %s\n", Counts(t.stream_errors).c_str());
  const placerec::v1::GetStatsResponse& b = r.before;
  if (r.after) {
    std::printf("  server: scenes %lld -> %lld, loops %lld -> %lld, index memory %.1f -> %.1f MB\n",
                static_cast<long long>(b.scenes()), static_cast<long long>(r.after->scenes()),
                static_cast<long long>(b.loops()), static_cast<long long>(r.after->loops()),
                static_cast<double>(b.index_memory_bytes()) / 1e6,
                static_cast<double>(r.after->index_memory_bytes()) / 1e6);
  } else {
    std::printf("  server: scenes %lld before; GetStats after the run failed\n",
                static_cast<long long>(b.scenes()));
  }
}

void PrintJson(const LoadResult& r) {
  const RobotTally& t = r.total;
  const LatencySummary latency = Summarize(t.latency_ms);
  JsonWriter json;
  json.BeginObject();
  json.Key("robots").Integer(r.options.robots);
  json.Key("mode").String(r.options.unary ? "unary" : "stream");
  json.Key("open_loop").Bool(r.options.open_loop()).Key("rate_per_robot").Number(r.options.rate);
  json.Key("window").Integer(r.options.unary ? 1 : r.options.effective_window());
  json.Key("images").Integer(r.images).Key("elapsed_s").Number(r.elapsed_s);
  json.Key("due").Integer(t.due).Key("sent").Integer(t.sent).Key("accepted").Integer(t.accepted);
  json.Key("accepted_per_s").Number(AcceptedPerSecond(r));
  json.Key("latency_ms").BeginObject();
  json.Key("p50").Number(latency.p50).Key("p95").Number(latency.p95);
  json.Key("p99").Number(latency.p99).Key("max").Number(latency.max);
  json.EndObject();
  json.Key("answers");
  WriteCounts(json, t.answers);
  json.Key("unanswered").Integer(t.unanswered);
  json.Key("dropped").BeginObject();
  json.Key("flow_control").Integer(t.dropped_flow_control).Key("window").Integer(t.dropped_window);
  json.Key("busy").Integer(t.dropped_busy);
  json.EndObject();
  json.Key("stream_errors");
  WriteCounts(json, t.stream_errors);
  json.Key("server_before");
  WriteServer(json, r.before);
  json.Key("server_after");
  if (r.after) {
    WriteServer(json, *r.after);
  } else {
    json.BeginObject().EndObject();
  }
  json.EndObject();
  std::cout << json.str() << std::endl;
}

}  // namespace placerec::cli::load
