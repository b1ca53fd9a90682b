// SPDX-License-Identifier: MIT
#include "quatd/web/foxglove.hpp"

#include <algorithm>
#include <cmath>
#include <span>

#include <nlohmann/json.hpp>

namespace quatd::web::foxglove {
namespace {

using nlohmann::json;

// foxglove.FrameTransform as published in github.com/foxglove/schemas
// (schemas/jsonschema/FrameTransform.json, MIT licence, Copyright (c) Foxglove Technologies
// Inc), descriptions shortened.
constexpr std::string_view kFrameTransformSchema = R"schema({
 "title":"foxglove.FrameTransform","description":"A transform between two reference frames in 3D space",
 "type":"object",
 "properties":{
  "timestamp":{"type":"object","title":"time","properties":{
   "sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},
  "parent_frame_id":{"type":"string"},
  "child_frame_id":{"type":"string"},
  "translation":{"title":"foxglove.Vector3","type":"object","properties":{
   "x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},
  "rotation":{"title":"foxglove.Quaternion","type":"object","properties":{
   "x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}})schema";

// quatd's own IMU message, after ROS sensor_msgs/Imu's fields (docs/web.md): Foxglove has no
// IMU schema of its own; its Plot panel plots any numeric field of a JSON channel.
constexpr std::string_view kImuSchema = R"schema({
 "title":"quatd.Imu","description":"One orientation record of quatd (docs/protocol.md)",
 "type":"object",
 "required":["timestamp","frame_id","seq","orientation","flags"],
 "properties":{
  "timestamp":{"type":"object","title":"time","required":["sec","nsec"],"properties":{
   "sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},
  "frame_id":{"type":"string"},
  "seq":{"type":"integer","minimum":0},
  "orientation":{"type":"object","required":["x","y","z","w"],"properties":{
   "x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}},
  "angular_velocity":{"type":"object","description":"body frame, rad/s, bias-corrected","properties":{
   "x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},
  "linear_acceleration":{"type":"object","description":"gravity-free, body frame, m/s^2","properties":{
   "x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},
  "yaw_pitch_roll_deg":{"type":"object","description":"intrinsic Z-Y-X, ENU","properties":{
   "yaw":{"type":"number"},"pitch":{"type":"number"},"roll":{"type":"number"}}},
  "flags":{"type":"array","items":{"type":"string"}}}})schema";

json time_json(std::uint64_t ns) {
  return {{"sec", ns / 1'000'000'000u}, {"nsec", ns % 1'000'000'000u}};
}

json quaternion_json(const client::Record& r) {
  return {{"x", r.values[1]}, {"y", r.values[2]}, {"z", r.values[3]}, {"w", r.values[0]}};
}

json vector_json(std::span<const double> v) {
  return {{"x", v[0]}, {"y", v[1]}, {"z", v[2]}};
}

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i)
    out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

constexpr double kDeg = 57.29577951308232;

}  // namespace

std::string server_info(std::string_view session_id) {
  return json{{"op", "serverInfo"},
              {"name", "quatd-web"},
              {"capabilities", json::array()},
              {"supportedEncodings", json::array()},
              {"metadata", {{"earth_frame", "ENU"}}},
              {"sessionId", session_id}}
      .dump();
}

std::string_view schema(std::uint32_t channel) {
  if (channel == kTransformChannel) return kFrameTransformSchema;
  if (channel == kImuChannel) return kImuSchema;
  return {};
}

std::string advertise() {
  auto channel = [](std::uint32_t id, std::string_view topic, std::string_view name) {
    return json{{"id", id},           {"topic", topic},       {"encoding", "json"},
                {"schemaName", name}, {"schema", schema(id)}, {"schemaEncoding", "jsonschema"}};
  };
  return json{{"op", "advertise"},
              {"channels",
               {channel(kTransformChannel, "/tf", "foxglove.FrameTransform"),
                channel(kImuChannel, "/imu", "quatd.Imu")}}}
      .dump();
}

std::string message_data(std::uint32_t subscription_id, std::uint64_t receive_ns,
                         std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(static_cast<char>(kOpMessageData));
  put_le(out, subscription_id, 4);
  put_le(out, receive_ns, 8);
  out.append(payload);
  return out;
}

std::uint64_t record_time_ns(const client::Record& r, std::uint64_t fallback_ns) noexcept {
  const auto utc = r.extra(client::Extra::kUtc);
  if (utc.empty() || !(utc[0] > 0)) return fallback_ns;
  return static_cast<std::uint64_t>(utc[0] * 1e9);
}

std::string transform_payload(const client::Record& r, std::uint64_t time_ns) {
  return json{{"timestamp", time_json(time_ns)},
              {"parent_frame_id", kParentFrame},
              {"child_frame_id", kChildFrame},
              {"translation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}}},
              {"rotation", quaternion_json(r)}}
      .dump();
}

std::string imu_payload(const client::Record& r, std::uint64_t time_ns) {
  const double w = r.values[0], x = r.values[1], y = r.values[2], z = r.values[3];
  // Intrinsic Z-Y-X of the sensor→earth rotation (docs/conventions.md).
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  const double pitch = std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0));
  const double roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  json j{
      {"timestamp", time_json(time_ns)},
      {"frame_id", kChildFrame},
      {"seq", r.seq},
      {"orientation", quaternion_json(r)},
      {"yaw_pitch_roll_deg", {{"yaw", yaw * kDeg}, {"pitch", pitch * kDeg}, {"roll", roll * kDeg}}},
      {"flags", json::array()}};
  for (auto name : client::flag_names(r.flags))
    j["flags"].push_back(name);
  if (auto v = r.extra(client::Extra::kRate); !v.empty()) j["angular_velocity"] = vector_json(v);
  if (auto v = r.extra(client::Extra::kLinAcc); !v.empty())
    j["linear_acceleration"] = vector_json(v);
  return j.dump();
}

std::string status(int level, std::string_view message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

std::optional<std::string> Subscriptions::apply(std::string_view text) {
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string())
    return "not a JSON object with a string \"op\"";
  const auto op = j["op"].get<std::string>();
  auto as_id = [](const json& v) -> std::optional<std::uint32_t> {
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xffffffffu) return std::nullopt;
    return static_cast<std::uint32_t>(v.get<std::uint64_t>());
  };
  std::optional<std::string> problem;
  if (op == "subscribe") {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array())
      return "subscribe without a \"subscriptions\" array";
    for (const auto& s : j["subscriptions"]) {
      const auto id = s.is_object() && s.contains("id") ? as_id(s["id"]) : std::nullopt;
      const auto ch =
          s.is_object() && s.contains("channelId") ? as_id(s["channelId"]) : std::nullopt;
      if (!id || !ch) {
        problem = "a subscription needs an unsigned 32-bit \"id\" and \"channelId\"";
        continue;
      }
      // Plain copies: g++ 12 at -Os takes *ch in the branches below for possibly uninitialised.
      const std::uint32_t sub = *id, channel = *ch;
      if (schema(channel).empty()) {
        problem = "no channel " + std::to_string(channel);
      } else if (subs_.size() >= kMaxSubscriptions) {
        problem = "more than " + std::to_string(kMaxSubscriptions) + " subscriptions";
      } else if (subs_.contains(sub)) {
        problem = "subscription id " + std::to_string(sub) + " is in use";
      } else {
        subs_[sub] = channel;
      }
    }
    return problem;
  }
  if (op == "unsubscribe") {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array())
      return "unsubscribe without a \"subscriptionIds\" array";
    for (const auto& v : j["subscriptionIds"]) {
      const auto id = as_id(v);
      if (!id || subs_.erase(*id) == 0) problem = "no subscription " + v.dump();
    }
    return problem;
  }
  return "unsupported op \"" + op + "\"";
}

}  // namespace quatd::web::foxglove
