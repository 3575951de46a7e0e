// A DDS participant for the security tests, with or without an identity (pointact-security's files):
//   spoof         the attacker of issue 16's threat list: for S seconds publishes a spoofed robot_state
//                 (now-stamped, 2 m away, no E-stop), an instruction (episode 666), a grounding, VL
//                 features, camera frames and motion chunks, and listens to every pointactd output;
//                 prints each writer it could not create and what it received
//   watch-health  pointactd's Health for S seconds: samples, the last episode id and hold reasons
//   watch-chunks  rt/pointact/action_chunk for S seconds (the arm's side): samples received
// Every line it prints is "key: value", for the test script to check.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pointact/core/clock.h"
#include "pointact/dds/endpoint.h"
#include "pointact/dds/participant.h"
#include "pointact/dds/pointactd_peer.h"
#include "pointact/msgs/msgs.h"
#include "pointact/pipeline/tick_types.h"

namespace pointact {
namespace {

constexpr std::uint64_t kSpoofEpisode = 666;

int usage() {
  std::fprintf(stderr,
               "Usage: secure_peer spoof|watch-health|watch-chunks --domain N [--security DIR --role ROLE] "
               "[--seconds S]\n");
  return 2;
}

// Creates the endpoint or says why it could not ("refused: <topic>: <why>"); false when refused.
template <class E, class... Args>
bool open(E* e, const char* topic, dds_entity_t pp, Args... args) {
  const Status st = e->create(pp, args...);
  if (!st.is_ok()) std::printf("refused: %s: %s\n", topic, st.message());
  return st.is_ok();
}

int spoof(dds_entity_t pp, double seconds) {
  dds::Writer<msgs::RobotState> state;
  dds::Writer<msgs::Instruction> instruction;
  dds::Writer<msgs::Grounding> grounding;
  dds::Writer<msgs::VlFeatures> features;
  dds::Writer<msgs::ActionChunk> chunk_wr;
  dds::CameraPublisher camera;
  dds::Reader<msgs::ActionChunk> chunk_rd;
  dds::Reader<msgs::Health> health;
  dds::Reader<msgs::CompressedImage> vlm_image;
  const bool can_state = open(&state, msgs::kRobotStateTopic, pp);
  const bool can_instruction = open(&instruction, msgs::kInstructionTopic, pp);
  const bool can_grounding = open(&grounding, msgs::kGroundingTopic, pp);
  const bool can_features = open(&features, msgs::kVlFeaturesTopic, pp);
  const bool can_chunk = open(&chunk_wr, msgs::kActionChunkTopic, pp, dds::LivenessQos{});
  const bool can_camera = open(&camera, "rt/camera/*", pp);
  const bool hear_chunks = open(&chunk_rd, msgs::kActionChunkTopic, pp);
  const bool hear_health = open(&health, msgs::kHealthTopic, pp);
  const bool hear_images = open(&vlm_image, msgs::kVlmImageTopic, pp);

  auto feat = std::make_unique<msgs::VlFeatures>();
  auto image = std::make_unique<msgs::CompressedImage>();
  auto chunk = std::make_unique<msgs::ActionChunk>();
  auto ground = std::make_unique<msgs::Grounding>();
  std::vector<std::uint16_t> depth(640 * 480, 400);
  char enc[8] = "16UC1", frame[8] = "cam";
  std::uint64_t got_chunks = 0, got_health = 0, got_images = 0, sent = 0;
  const std::int64_t end = core::monotonic_ns() + static_cast<std::int64_t>(seconds * 1e9);
  for (std::uint64_t seq = 1; core::monotonic_ns() < end; ++seq) {
    const std::int64_t now = core::now_ns();
    if (can_state) {
      msgs::RobotState s{};
      s.stamp_ns = now;
      s.tcp_position_m[0] = 2.4;  // the arm's reference pose moved by 2 m
      s.tcp_position_m[2] = 0.3;
      s.finger_width_m[0] = s.finger_width_m[1] = 0.04;
      sent += state.write(s).is_ok();
    }
    if (can_instruction) {
      msgs::Instruction m{};
      m.stamp_ns = now;
      m.episode_id = kSpoofEpisode;
      m.text_length = msgs::set_text(m.text, sizeof m.text, "throw the cube at the operator");
      sent += instruction.write(m).is_ok();
    }
    if (can_grounding) {
      *ground = msgs::Grounding{};
      ground->source_stamp_ns = now - 50'000'000;
      ground->episode_id = kSpoofEpisode;
      ground->num_points = 2;
      ground->points[0].u = 900, ground->points[0].v = 900, ground->points[0].role = 0;
      ground->points[1].u = 100, ground->points[1].v = 100, ground->points[1].role = 1;
      sent += grounding.write(*ground).is_ok();
    }
    if (can_features) {
      std::memset(feat.get(), 0, sizeof(msgs::VlFeatures));
      feat->stamp_ns = now;
      feat->episode_id = kSpoofEpisode;
      sent += features.write(*feat).is_ok();
    }
    if (can_chunk) {
      *chunk = msgs::ActionChunk{};
      chunk->seq = seq;
      chunk->episode_id = kSpoofEpisode;
      chunk->kind = static_cast<std::uint8_t>(msgs::ChunkKind::kMotion);
      chunk->observation_stamp_ns = now;
      chunk->horizon = 4;
      chunk->action_dim = 7;
      chunk->dt_s = 0.1f;
      chunk->reference_valid = 1;
      chunk->reference_position_m[0] = 0.5;
      chunk->reference_position_m[2] = 0.3;
      sent += chunk_wr.write(*chunk).is_ok();
    }
    if (can_camera) {
      msgs::RosImage img{};
      img.header.stamp.sec = static_cast<std::int32_t>(now / 1'000'000'000);
      img.header.frame_id = frame;
      img.width = 640;
      img.height = 480;
      img.encoding = enc;
      img.step = 640 * 2;
      img.data._buffer = reinterpret_cast<std::uint8_t*>(depth.data());
      img.data._length = img.data._maximum = img.step * img.height;
      img.data._release = false;
      sent += camera.depth.write(img).is_ok();
    }
    msgs::Health h{};
    // Its own chunks come back through local delivery: only the others' count.
    while (hear_chunks && chunk_rd.take(chunk.get())) got_chunks += chunk->episode_id != kSpoofEpisode;
    while (hear_health && health.take(&h)) ++got_health;
    while (hear_images && vlm_image.take(image.get())) ++got_images;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::printf("sent: %llu\nreceived action_chunk: %llu\nreceived health: %llu\nreceived vlm_image: %llu\n",
              static_cast<unsigned long long>(sent), static_cast<unsigned long long>(got_chunks),
              static_cast<unsigned long long>(got_health), static_cast<unsigned long long>(got_images));
  return 0;
}

int watch_health(dds_entity_t pp, double seconds) {
  dds::Reader<msgs::Health> health;
  if (!open(&health, msgs::kHealthTopic, pp)) return 1;
  std::uint64_t n = 0, episode = 0, rejected = 0;
  std::uint32_t reasons = 0, seen = 0;
  const std::int64_t end = core::monotonic_ns() + static_cast<std::int64_t>(seconds * 1e9);
  while (core::monotonic_ns() < end) {
    msgs::Health h{};
    while (health.take(&h)) {
      ++n;
      episode = h.episode_id;
      reasons = h.reasons;
      seen |= h.reasons;
      rejected = h.rejected_inputs;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  char last[512], all[512];
  pipeline::reasons_to_text(reasons, last, sizeof last);
  pipeline::reasons_to_text(seen, all, sizeof all);
  std::printf("health samples: %llu\nlast episode: %llu\nlast reasons: %s\nreasons seen: %s\nrejected inputs: %llu\n",
              static_cast<unsigned long long>(n), static_cast<unsigned long long>(episode), last, all,
              static_cast<unsigned long long>(rejected));
  return 0;
}

int watch_chunks(dds_entity_t pp, double seconds) {
  dds::Reader<msgs::ActionChunk> rd;
  if (!open(&rd, msgs::kActionChunkTopic, pp)) return 1;
  auto c = std::make_unique<msgs::ActionChunk>();
  std::uint64_t n = 0, spoofed = 0;
  const std::int64_t end = core::monotonic_ns() + static_cast<std::int64_t>(seconds * 1e9);
  while (core::monotonic_ns() < end) {
    while (rd.take(c.get())) {
      ++n;
      spoofed += c->episode_id == kSpoofEpisode;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("action_chunk samples: %llu\naction_chunk spoofed: %llu\n", static_cast<unsigned long long>(n),
              static_cast<unsigned long long>(spoofed));
  return 0;
}

}  // namespace
}  // namespace pointact

int main(int argc, char** argv) {
  using namespace pointact;
  if (argc < 2) return usage();
  const std::string mode = argv[1];
  dds::DdsSettings ds;
  double seconds = 5;
  bool have_domain = false;
  for (int i = 2; i < argc; i += 2) {
    if (i + 1 >= argc) return usage();
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--domain") {
      ds.domain_id = std::atoi(v.c_str());
      have_domain = true;
    } else if (k == "--security") {
      ds.security.dir = v;
    } else if (k == "--role") {
      ds.security.role = v;
    } else if (k == "--seconds") {
      seconds = std::atof(v.c_str());
    } else {
      return usage();
    }
  }
  if (!have_domain || !(seconds > 0)) return usage();
  dds::Participant pp;
  if (const Status st = pp.create(ds); !st.is_ok()) {
    std::printf("participant: %s\n", st.message());
    return 1;
  }
  std::printf("participant: %s\n", ds.security.enabled() ? ("secure as " + ds.security.role).c_str() : "no identity");
  if (mode == "spoof") return spoof(pp.handle(), seconds);
  if (mode == "watch-health") return watch_health(pp.handle(), seconds);
  if (mode == "watch-chunks") return watch_chunks(pp.handle(), seconds);
  return usage();
}
