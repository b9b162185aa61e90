#pragma once
/// @file frame_protocol.hpp
/// The simulator's name for the shared frame-server framing (components/pcle/protocol): the
/// frame server encodes exactly what pcle_bridge decodes.

#include "endoscan/pcle/frame_protocol.hpp"

namespace endoscan::sim {

using pcle::bytes_per_pixel;
using pcle::decode_error_name;
using pcle::decode_header;
using pcle::DecodeError;
using pcle::encode_frame;
using pcle::encode_header;
using pcle::Frame;
using pcle::FrameDecoder;
using pcle::FrameDecoderConfig;
using pcle::FrameDecoderStats;
using pcle::FrameHeader;
using pcle::kDecodeErrorKinds;
using pcle::kFrameHeaderBytes;
using pcle::kFrameMagic;
using pcle::kFrameProtocolVersion;
using pcle::PixelFormat;

}  // namespace endoscan::sim
