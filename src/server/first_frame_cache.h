// FirstFrameCache: the first frame every new session gets, encoded once.
//
// A session starts with an unasked frame: the sequence header and an I-frame (a full render) of
// the first scene from its default view. For sessions that start the same way (same scene,
// tolerance, view; no message from the client yet) that frame and the encoder state after it
// are the same every time, since the encoder is deterministic. So the server keeps the first
// such session's messages and a copy of its stream, and a new session starts from copies of
// them: a memory copy of one reference instead of a full render. That makes connecting cheap,
// which is what let clients that connect, take their first frame and go, over and over, slow
// the others down (bench-load, docs/results.md). Only transports whose stream can be copied
// (SessionStream::clone: the IBRAC one) are cached.
//
// Thread-safe. Message is the server's outgoing message type (web_server.cpp).
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "server/session_stream.h"

namespace ibrac::server {

template <class Message>
class FirstFrameCache {
 public:
  // A copy of the cached stream and messages, if there are any for `transport` (the session's:
  // an IBRAC first frame must never start a video session).
  bool get(Transport transport, std::unique_ptr<SessionStream>* stream,
           std::vector<Message>* messages) const {
    std::lock_guard lock(mu_);
    if (!stream_ || stream_->transport() != transport) return false;
    std::unique_ptr<SessionStream> copy = stream_->clone();
    if (!copy) return false;
    *stream = std::move(copy);
    *messages = messages_;
    return true;
  }

  // Keeps a copy of `stream` (right after its first frame) and the messages that carried it;
  // the first store wins. False when the stream cannot be copied.
  bool put(const SessionStream& stream, const std::vector<Message>& messages) {
    std::unique_ptr<SessionStream> copy = stream.clone();
    if (!copy) return false;
    std::lock_guard lock(mu_);
    if (stream_) return true;
    stream_ = std::move(copy);
    messages_ = messages;
    return true;
  }

 private:
  mutable std::mutex mu_;
  std::unique_ptr<SessionStream> stream_;
  std::vector<Message> messages_;
};

}  // namespace ibrac::server
