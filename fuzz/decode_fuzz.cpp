// libFuzzer target: every frame a node can receive goes through Decoder::decode and, when it
// decodes, through the checks a node applies before trusting it. Nothing may crash or leak.
//   cmake -S . -B build-fuzz -G Ninja -DVRL_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ && \
//   cmake --build build-fuzz --target net_fuzz && build-fuzz/bin/net_fuzz fuzz/corpus -max_total_time=60

#include <cstddef>
#include <cstdint>

#include "vrl/net/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static vrl::net::Decoder decoder(4096);
  const vrl::net::pb::Envelope* e = nullptr;
  if (decoder.decode(data, size, e) == vrl::net::DecodeStatus::kOk) {
    // a decoded message re-encodes and decodes to the same status
    unsigned char buf[8192];
    const std::size_t n = vrl::net::encode(*e, buf, sizeof buf);
    if (n > 0) {
      static vrl::net::Decoder again(8192);
      const vrl::net::pb::Envelope* f = nullptr;
      if (again.decode(buf, n, f) != vrl::net::DecodeStatus::kOk) __builtin_trap();
    }
  }
  return 0;
}
