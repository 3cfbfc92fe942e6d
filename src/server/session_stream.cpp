#include "server/session_stream.h"

namespace ibrac::server {

bool transport_available(Transport) {
  return true;  // this build has the video encoder (src/video/)
}

StatusOr<std::unique_ptr<SessionStream>> create_session_stream(
    Transport transport, std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config, const VideoSettings& video) {
  if (transport == Transport::kIbrac)
    return create_ibrac_stream(std::move(renderer), width, height, config);
  // A video stream's references never leave the server: one slot, its own policy.
  EncoderConfig one = config;
  one.max_references = 1;
  return create_video_stream(transport, std::move(renderer), width, height, one, video);
}

}  // namespace ibrac::server
