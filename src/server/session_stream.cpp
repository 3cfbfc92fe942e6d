#include "server/session_stream.h"

namespace ibrac::server {

bool transport_available(Transport t) {
  return t == Transport::kIbrac;
}

StatusOr<std::unique_ptr<SessionStream>> create_session_stream(
    Transport transport, std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config, const VideoSettings& video) {
  (void)video;
  if (transport == Transport::kIbrac)
    return create_ibrac_stream(std::move(renderer), width, height, config);
  return unsupported(std::string("transport ") + transport_name(transport) +
                     " is not in this build");
}

}  // namespace ibrac::server
