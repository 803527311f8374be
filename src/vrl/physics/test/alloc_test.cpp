// step() must not allocate: count global operator new calls around it. Also times a step.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "helpers.h"
#include "vrl/physics/arm_world.h"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace vrl::physics {
namespace {

TEST(ArmWorldAlloc, StepAndReadingsDoNotAllocate) {
  ArmWorld w(testing::arm_params(true));
  w.reset(0.0, 0.05);
  const long before = g_allocations.load();
  double sink = 0.0;
  const auto start = std::chrono::steady_clock::now();
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    w.command_hand(0.001 * (i % 50), 0.01, 0.0);
    w.step(0.001);
    sink += w.hand_x_m() + w.pole_theta_rad() + w.marker_position(Marker::kPoleTip)[0];
  }
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(g_allocations.load(), before);
  std::printf("ArmWorld with pole: %.2f us per 1 ms step (sink %.3f)\n", us / n, sink);
}

}  // namespace
}  // namespace vrl::physics
