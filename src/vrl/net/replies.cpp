#include "vrl/net/replies.h"

namespace vrl::net {

std::string bounded(std::string_view text) {
  if (text.size() <= kMaxTextBytes) return std::string(text);
  return std::string(text.substr(0, kMaxTextBytes - 20)) + " ... (cut)";
}

void set_refused(pb::Envelope& reply, std::string_view reason) {
  auto* r = reply.mutable_refused();
  r->set_reason(bounded(reason));
  r->set_protocol_min(kProtocolMinVersion);
  r->set_protocol_max(kProtocolVersion);
}

void set_ack(pb::Envelope& reply, std::string_view state) { reply.mutable_ack()->set_state(std::string(state)); }

std::string body_name(const pb::Envelope& e) {
  const auto* field = pb::Envelope::descriptor()->FindFieldByNumber(static_cast<int>(e.body_case()));
  return field != nullptr ? field->name() : "message";
}

}  // namespace vrl::net
