// SPDX-License-Identifier: MIT
// Socket protocol v1 (docs/protocol.md): command parsing and record encoding.
// Pure functions: no sockets, no clocks, so every byte can be tested.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include <tl/expected.hpp>

#include "quatd/daemon/frames.hpp"
#include "quatd/daemon/snapshot.hpp"

namespace quatd::daemon {

inline constexpr int kProtocolVersion = 1;
/// A command line longer than this (without its '\n') closes the connection.
inline constexpr std::size_t kMaxLineBytes = 4096;
/// `watch` rates: 0 (every sample) or [kMinWatchRateHz, kMaxWatchRateHz]. The floor is one
/// record per 1000 s of sample time; below it the period would no longer be a useful number
/// of nanoseconds (1e-10 Hz is 317 years) and is refused with an ERROR rather than clamped.
inline constexpr double kMinWatchRateHz = 1e-3;
inline constexpr double kMaxWatchRateHz = 1e6;

enum class Format { kQuaternion, kMatrix, kEuler, kRaw };
enum class Encoding { kJson, kBinary };
/// How a watch's records travel: on the connection itself, or through a shared-memory ring
/// whose descriptor comes with the WATCH answer (binary frames, Unix socket only).
enum class StreamTransport { kSocket, kShm };
std::string_view to_string(Format f) noexcept;
std::string_view to_string(Encoding e) noexcept;

/// What a watching client receives. Defaults: quaternion, json, every sample, ENU, FLU.
struct StreamSettings {
  Format format = Format::kQuaternion;
  Encoding encoding = Encoding::kJson;
  double rate_hz = 0.0;  ///< at most this many records per second of sample time; 0: every one
  EarthFrame frame = EarthFrame::kEnu;
  std::uint32_t extras = 0;  ///< client::Extra bits every record carries (watch "extras")
  BodyFrame body = BodyFrame::kFlu;
  bool triggers = false;  ///< TRIGGER records of the trigger lines too (watch "triggers")
  StreamTransport transport = StreamTransport::kSocket;  ///< watch "transport"
  friend bool operator==(const StreamSettings&, const StreamSettings&) = default;
};

/// `watch`: enable=false stops the stream; absent fields take StreamSettings' defaults
/// (`frame`, `body`: the configured defaults).
struct WatchCommand {
  bool enable = true;
  std::optional<Format> format;
  std::optional<Encoding> encoding;
  std::optional<double> rate_hz;
  std::optional<EarthFrame> frame;
  std::uint32_t extras = 0;  ///< client::Extra bits; absent: none
  std::optional<BodyFrame> body;
  bool triggers = false;
  /// `"source":"NAME"`: which IMU to stream (and poll, get and control); absent: the first.
  std::optional<std::string> source;
  /// `"transport":"shm"`: records into a shared-memory ring (`encoding` binary only).
  StreamTransport transport = StreamTransport::kSocket;
};
struct PollCommand {};
struct StatusCommand {};
struct ResetCommand {};
struct SetHeadingCommand {
  double deg = 0.0;  ///< new yaw, degrees, in `frame`'s sense (ENU: counter-clockwise from east)
  std::optional<EarthFrame> frame;  ///< absent: the configured default frame
};
struct TareCommand {};
/// Speed aiding from a client (docs/vehicle.md): the vehicle's forward speed, held for
/// Pipeline::kAidHoldNs.
struct AidCommand {
  double speed_m_s = 0.0;
};

/// `get`: the orientation at an instant (History), on the records' `t` clock or on UTC.
struct GetCommand {
  std::int64_t at_ns = 0;  ///< `at` (s) in ns: records' t, or ns since 1970 when `utc`
  bool utc = false;        ///< `"clock":"utc"`; default `"t"`, the records' own clock
};
/// |at| beyond this (about 285 years of seconds) is refused: the instant must fit in int64 ns.
inline constexpr double kMaxGetAtS = 9e9;

using Command = std::variant<WatchCommand, PollCommand, StatusCommand, ResetCommand,
                             SetHeadingCommand, TareCommand, AidCommand, GetCommand>;

/// Parses one line (without '\n'). The error message names what was wrong, e.g.
/// "watch: unknown format 'quat' (expected quaternion, matrix, euler or raw)".
tl::expected<Command, std::string> parse_command(std::string_view line);

/// "watch", "poll", … as in the `cmd` field.
std::string_view command_name(const Command& c) noexcept;
/// True for commands that change the filter (refused unless allowed, docs/protocol.md).
bool is_control(const Command& c) noexcept;

/// `{"class":"VERSION","release":"X.Y.Z","proto":1}\n`.
std::string version_line(std::string_view release);
/// `{"class":"ERROR","message":"..."}\n`.
std::string error_line(std::string_view message);
/// `{"class":"WATCH","enable":true,"format":...,"encoding":...,"rate":...,"frame":...,
/// "body":...}\n`, with `"source":...` when `source` is not empty (several sources).
std::string watch_line(bool enable, const StreamSettings& s, std::string_view source = {});
/// The shape of a watch's shared-memory ring, for its WATCH answer.
struct RingDescription {
  std::uint32_t slots = 0;
  std::uint32_t slot_size = 0;
  std::uint32_t frame_size = 0;
  std::uint32_t header_size = 0;
  std::uint32_t version = 0;
  std::uint64_t start = 0;  ///< the ring index of the first record after this answer
};
/// The WATCH answer of a `"transport":"shm"` watch: watch_line()'s keys plus
/// `"transport":"shm","ring":{"version":…,"header_size":…,"slots":…,"slot_size":…,
/// "frame_size":…,"start":…}`.
std::string watch_line(const StreamSettings& s, std::string_view source,
                       const RingDescription& ring);

/// How one record is encoded for a client.
struct EncodeOptions {
  Format format = Format::kQuaternion;
  Encoding encoding = Encoding::kJson;
  EarthFrame frame = EarthFrame::kEnu;
  std::uint32_t extras = 0;       ///< client::Extra bits
  std::uint16_t extra_flags = 0;  ///< OR-ed in (kFlagStale, which clears the valid bits)
  std::int64_t publish_ns = 0;    ///< host monotonic time of publication, for "latency"
  BodyFrame body = BodyFrame::kFlu;
  /// A JSON orientation record's head in place of `{"class":"ORIENTATION","seq":N` (what
  /// follows is `,"t":…`): a TRIGGER record's own class, name and count.
  std::string_view json_head{};
  /// `,"source":"NAME"` after the head of a JSON record when not empty (several sources).
  std::string_view source{};
};
/// The options a client's stream settings ask for.
inline EncodeOptions encode_options(const StreamSettings& s, std::uint16_t extra_flags = 0,
                                    std::int64_t publish_ns = 0) {
  return {s.format, s.encoding, s.frame, s.extras, extra_flags, publish_ns, s.body};
}

/// One record of `snap` as the client asked for it: a JSON line ending in '\n', or a binary
/// frame (docs/protocol.md).
std::string encode_record(const Snapshot& snap, const EncodeOptions& options);
/// encode_record() without extras.
inline std::string encode_record(const Snapshot& snap, Format format, Encoding encoding,
                                 EarthFrame frame, std::uint16_t extra_flags = 0) {
  return encode_record(snap, EncodeOptions{format, encoding, frame, 0, extra_flags, 0});
}

/// The answer to `poll`: the JSON record of `snap` with `"poll":true`, so that a client that
/// also watches a JSON stream can tell it from the stream's records.
std::string poll_answer(const Snapshot& snap, const EncodeOptions& options);
inline std::string poll_answer(const Snapshot& snap, Format format, EarthFrame frame,
                               std::uint16_t extra_flags) {
  return poll_answer(snap, EncodeOptions{format, Encoding::kJson, frame, 0, extra_flags, 0});
}

/// The answer to `get`: the JSON record of `snap` (History::at) with `"get":true`.
std::string get_answer(const Snapshot& snap, const EncodeOptions& options);
/// A TRIGGER record: the edge `seq` of line `name` at `t_ns`, with the orientation at that
/// instant in the client's settings (`{"class":"TRIGGER","name":...,"seq":...,"t":...,"q":...}`;
/// a raw watch gets a quaternion), or `"error":"..."` when there is none.
std::string trigger_record(std::string_view name, std::uint64_t seq, std::int64_t t_ns,
                           const tl::expected<Snapshot, std::string>& at,
                           const EncodeOptions& options);

/// The values of the extras in `mask` (client::kExtras order) for `snap` seen in `frames`,
/// written to `out`; returns how many.
std::size_t extra_values(const Snapshot& snap, OutputFrames frames, std::uint32_t mask,
                         std::int64_t publish_ns, std::span<double> out) noexcept;

/// The names of the set flag bits, in bit order ("initializing", "rest", …).
std::string flags_json(std::uint16_t flags);

}  // namespace quatd::daemon
