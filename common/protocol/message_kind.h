// The first byte of every tagged message of the frame protocol (docs/PROTOCOL.md), and the tags.
//
// Tile runs and end-of-repetition markers share one tag (kTagTileData) because MPI keeps messages in
// order only per (source, tag): a compute rank's EndOfRepetition(r) must arrive after all its runs of
// repetition r. The kind byte tells them apart.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "common/base/error.h"
#include "common/protocol/wire.h"

namespace tessera {

enum class MessageKind : uint8_t {
  TileRuns = 1,             // compute -> display, kTagTileData
  EndOfRepetition = 2,      // compute -> display, kTagTileData
  TileDone = 3,             // display -> master, kTagToMaster
  Swap = 4,                 // master -> display, kTagToDisplay
  PosterRequest = 5,        // master -> display, kTagToDisplay
  PosterRows = 6,           // display -> master, kTagToMaster
  FrameStats = 7,           // every rank -> master, kTagToMaster
  DataSummary = 8,          // compute -> master, kTagToMaster, once after loading
  FrameSpec = 9,            // master -> every other rank, kTagFrame, once per frame (and the quit)
  DataRequest = 10,         // master -> compute, kTagFrame: load the share again with another field
  PreviewRows = 11,         // display -> master, kTagToMaster: a scaled copy of a tile (the control window)
  KeyPress = 12,            // display -> master, kTagKeys: a key pressed in a tile window
  PosterSegments = 13,      // display -> master, kTagToMaster: a tile's poster rows, compressed
  RepetitionResolved = 14,  // display -> compute, kTagCredit: a repetition is resolved (flow control)
};

// kTagKeys has its own tag because key presses come at any time, also between frames; kTagCredit
// because a compute rank waits for it between repetitions, with tile data and frame specs queued.
inline constexpr int kTagTileData = 1, kTagToMaster = 2, kTagToDisplay = 3, kTagFrame = 4, kTagKeys = 5,
                     kTagCredit = 6;

// Human-readable name used in error messages ("tile runs", "end-of-repetition", ...).
constexpr const char* messageKindName(MessageKind kind) {
  switch (kind) {
    case MessageKind::TileRuns:
      return "tile runs";
    case MessageKind::EndOfRepetition:
      return "end-of-repetition";
    case MessageKind::TileDone:
      return "tile-done";
    case MessageKind::Swap:
      return "swap";
    case MessageKind::PosterRequest:
      return "poster-request";
    case MessageKind::PosterRows:
      return "poster-rows";
    case MessageKind::FrameStats:
      return "frame-stats";
    case MessageKind::DataSummary:
      return "data-summary";
    case MessageKind::FrameSpec:
      return "frame spec";
    case MessageKind::DataRequest:
      return "data-request";
    case MessageKind::PreviewRows:
      return "preview-rows";
    case MessageKind::KeyPress:
      return "key-press";
    case MessageKind::PosterSegments:
      return "poster-segments";
    case MessageKind::RepetitionResolved:
      return "repetition-resolved";
  }
  return "unknown";
}

constexpr bool isMessageKind(uint8_t byte) {
  return byte >= uint8_t(MessageKind::TileRuns) && byte <= uint8_t(MessageKind::RepetitionResolved);
}

// The kind of a received message, for dispatching on a tag that carries several kinds. Throws
// RuntimeError for an empty message or an unknown kind byte.
inline MessageKind peekMessageKind(std::span<const uint8_t> message) {
  if (message.empty()) throw RuntimeError("malformed message: empty, expected at least the kind byte");
  if (!isMessageKind(message[0]))
    throw RuntimeError("malformed message: unknown kind byte " + std::to_string(message[0]) +
                       ", expected 1 to 13");
  return MessageKind(message[0]);
}

// Reads the kind byte at the start of `r` and throws RuntimeError unless it is `expected`; the message
// names both kinds ("malformed swap message: kind byte is 1 (tile runs), expected 4").
inline void readKind(WireReader& r, MessageKind expected) {
  const uint8_t kind = r.u8();
  if (kind != uint8_t(expected))
    throw RuntimeError(std::string("malformed ") + messageKindName(expected) + " message: kind byte is " +
                       std::to_string(kind) + " (" +
                       (isMessageKind(kind) ? messageKindName(MessageKind(kind)) : "unknown") +
                       "), expected " + std::to_string(int(expected)));
}

}  // namespace tessera
