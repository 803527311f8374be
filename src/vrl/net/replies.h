#pragma once
// The replies every node builds the same way (internal to the nodes).

#include <cstddef>
#include <string>
#include <string_view>

#include "vrl/net/protocol.h"

namespace vrl::net {

/// The longest free text (reason, event) a node puts in a reply.
inline constexpr std::size_t kMaxTextBytes = 1024;

/// A text a peer can make long (a Stop's reason, a config error naming a key), cut to
/// kMaxTextBytes so that no reply can outgrow the frame limit because of it.
std::string bounded(std::string_view text);
/// Makes `reply` a Refused with `reason` (bounded) and this node's protocol range.
void set_refused(pb::Envelope& reply, std::string_view reason);
/// Makes `reply` an Ack with the node's state.
void set_ack(pb::Envelope& reply, std::string_view state);
/// The name of a request's body, for "does not handle ..." replies.
std::string body_name(const pb::Envelope& e);

}  // namespace vrl::net
