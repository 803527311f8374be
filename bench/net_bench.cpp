// Network figures (docs/performance.md, "Network"): a bare ZeroMQ round trip over loopback
// beside one lockstep control period of the networked virtual stage (three round trips plus
// the nodes' work), the codec and the simulated physics alone, and the realtime loop's jitter
// and sensor-to-command latency over a few seconds of 20 ms periods.

#include <benchmark/benchmark.h>

#include <thread>

#include "vrl/core/check.h"
#include "vrl/experiment/config.h"
#include "vrl/net/node_thread.h"
#include "vrl/net/remote_env.h"
#include "vrl/physics/arm_world.h"

namespace {

using namespace vrl;

// a bare DEALER/ROUTER echo of `bytes` bytes, the same framing as vrl's links
void BM_BareZmqRoundTrip(benchmark::State& state) {
  const auto bytes = static_cast<std::size_t>(state.range(0));
  zmq::context_t ctx(1);
  zmq::socket_t server(ctx, zmq::socket_type::router);
  server.set(zmq::sockopt::linger, 0);
  server.bind("tcp://127.0.0.1:*");
  const std::string ep = server.get(zmq::sockopt::last_endpoint);
  std::atomic<bool> quit{false};
  std::thread echo([&] {
    zmq::message_t id, delim, body;
    while (!quit.load()) {
      zmq::pollitem_t item{server.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, std::chrono::milliseconds(20)) == 0) continue;
      (void)server.recv(id);
      (void)server.recv(delim);
      (void)server.recv(body);
      server.send(id, zmq::send_flags::sndmore);
      server.send(delim, zmq::send_flags::sndmore);
      server.send(body, zmq::send_flags::none);
    }
  });
  zmq::socket_t client(ctx, zmq::socket_type::dealer);
  client.set(zmq::sockopt::linger, 0);
  client.connect(ep);
  std::string payload(bytes, 'x');
  zmq::message_t reply;
  for (auto _ : state) {
    client.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
    client.send(zmq::buffer(payload), zmq::send_flags::none);
    (void)client.recv(reply);
    (void)client.recv(reply);
  }
  quit.store(true);
  echo.join();
}
BENCHMARK(BM_BareZmqRoundTrip)->Arg(48)->Arg(512)->UseRealTime();

// one lockstep control period: set point to the robot (20 physics steps), its hand truth to
// the device, the reading to the virtual space, the state back
void BM_LockstepPeriod(benchmark::State& state) {
  auto c = experiment::load_config("", {"run.env=\"virtual\""});
  net::NodeThread robot(net::pb::ROBOT, c.net), device(net::pb::DEVICE, c.net), virt(net::pb::VIRTUAL, c.net);
  net::RemoteOptions o;
  o.endpoints = {robot.endpoint(), device.endpoint(), virt.endpoint(), /*tracker=*/""};
  net::RemoteEnv env(c, o);
  core::Rng rng(1);
  env.reset(rng);
  std::int64_t periods = 0;
  for (auto _ : state) {
    const auto r = env.step(0.0, rng);
    periods += r.control_steps;
    if (r.status != envs::StepStatus::kRunning) env.reset(rng);
  }
  // seconds per control period
  state.counters["per_period"] =
      benchmark::Counter(static_cast<double>(periods), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_LockstepPeriod)->UseRealTime()->MinTime(2.0);

// the simulated arm's share of a period: 20 MuJoCo steps of 1 ms
void BM_PhysicsPeriod(benchmark::State& state) {
  physics::ArmParams a;
  a.model_path = physics::bundled_model_path(false);
  physics::ArmWorld w(a);
  w.reset(0.0);
  for (auto _ : state) {
    w.command_hand(0.0, 0.0, 0.0);
    for (int k = 0; k < 20; ++k) w.step(0.001);
    benchmark::DoNotOptimize(w.hand_x_m());
  }
}
BENCHMARK(BM_PhysicsPeriod);

// encoding and checked decoding of the largest message of a period (RobotState, 20 samples)
void BM_CodecRobotState(benchmark::State& state) {
  net::pb::Envelope e;
  e.set_protocol(net::kProtocolVersion);
  auto* rs = e.mutable_robot_state();
  for (int k = 0; k < 20; ++k) {
    rs->add_truth_t_s(0.001 * k);
    rs->add_truth_x_m(0.01);
    rs->add_truth_z_m(0.7);
  }
  std::vector<unsigned char> buf(4096);
  net::Decoder d;
  for (auto _ : state) {
    const auto n = net::encode(e, buf.data(), buf.size());
    const net::pb::Envelope* out = nullptr;
    benchmark::DoNotOptimize(d.decode(buf.data(), n, out));
  }
}
BENCHMARK(BM_CodecRobotState);

// vrl's own work in one period without the network and without the simulated arm: the six
// messages encoded and decoded, the robot's set-point checks, the device's sampling and the
// virtual space's estimator and eq. (1); the robot's reply is one recorded period
void BM_PeriodWithoutNetwork(benchmark::State& state) {
  const experiment::Config c = experiment::load_config("", {"run.env=\"virtual\""});
  net::EventLog log("bench");
  log.set_echo(false);
  net::RobotNode robot(c.net, log);
  net::DeviceNode device(log);
  net::VirtualNode virt(log);
  net::pb::Hello h;
  h.set_config_toml(experiment::to_toml(c));
  h.set_clock(net::pb::LOCKSTEP);
  robot.open(h);
  device.open(h);
  virt.open(h);
  net::pb::Envelope start, sp, di, vi, r1, r2, r3, ack;
  for (auto* e : {&sp, &di, &vi, &r1, &r2, &r3}) e->set_protocol(net::kProtocolVersion);
  start.mutable_trial_start();
  const double now = 1.0;
  robot.handle(start, now, ack);
  device.handle(start, now, ack);
  virt.handle(start, now, ack);
  std::vector<unsigned char> buf(65536);
  net::Decoder dec;
  const net::pb::Envelope* in = nullptr;
  // one hop: encode, decode on the other side, as a Client and a Server do
  const auto hop = [&](const net::pb::Envelope& e) {
    const auto n = net::encode(e, buf.data(), buf.size());
    VRL_CHECK(dec.decode(buf.data(), n, in) == net::DecodeStatus::kOk);
    return in;
  };
  std::int64_t period = 0;
  double t = 0.0;
  net::SetPointGuard guard(c.net, c.timing.control_dt_s);
  for (auto _ : state) {
    auto* p = sp.mutable_set_point();
    p->set_period(++period);
    p->set_t_s(t);
    if (period == 1) robot.handle(*hop(sp), now, r1);  // one real period, then replayed
    benchmark::DoNotOptimize(guard.check(hop(sp)->set_point(), true, 0.0));
    guard.accept(sp.set_point());
    auto* d = di.mutable_device_input();
    d->set_period(period);
    d->set_t_s(t + 0.02);
    const auto* rs = hop(r1);
    *d->mutable_truth_t_s() = rs->robot_state().truth_t_s();
    for (auto& tt : *d->mutable_truth_t_s()) tt += t;
    *d->mutable_truth_x_m() = rs->robot_state().truth_x_m();
    *d->mutable_truth_z_m() = rs->robot_state().truth_z_m();
    device.handle(*hop(di), now, r2);
    auto* v = vi.mutable_virtual_input();
    v->set_period(period);
    v->set_t_s(t + 0.02);
    *v->mutable_reading() = hop(r2)->device_reading();
    virt.handle(*hop(vi), now, r3);
    benchmark::DoNotOptimize(hop(r3));
    t += 0.02;
  }
}
BENCHMARK(BM_PeriodWithoutNetwork);

// realtime: 20 ms periods on absolute deadlines for about 6 s; jitter and sensor-to-command
void BM_RealtimeLoop(benchmark::State& state) {
  auto c = experiment::load_config("", {"run.env=\"virtual\"", "net.clock=\"realtime\""});
  net::NodeThread robot(net::pb::ROBOT, c.net), device(net::pb::DEVICE, c.net), virt(net::pb::VIRTUAL, c.net);
  net::RemoteOptions o;
  o.endpoints = {robot.endpoint(), device.endpoint(), virt.endpoint(), /*tracker=*/""};
  net::Spread late, cycle, lat;
  std::uint64_t overruns = 0;
  for (auto _ : state) {
    net::RemoteEnv env(c, o);
    core::Rng rng(1);
    env.reset(rng);
    std::int64_t periods = 0;
    while (periods < 300) {
      const auto r = env.step(0.0, rng);
      periods += r.control_steps;
      if (r.status != envs::StepStatus::kRunning) env.reset(rng);
    }
    env.stop_all("benchmark done");
    std::vector<double> a, b, l;
    for (const auto& t : env.timing().records()) {
      a.push_back(t.wake_late_s);
      b.push_back(t.cycle_s);
      l.push_back(t.latency_s);
    }
    late = net::spread(a);
    cycle = net::spread(b);
    lat = net::spread(l);
    overruns = env.timing().overruns();
  }
  state.counters["jitter_median_us"] = late.median * 1e6;
  state.counters["jitter_p99_us"] = late.p99 * 1e6;
  state.counters["jitter_max_us"] = late.max * 1e6;
  state.counters["cycle_median_us"] = cycle.median * 1e6;
  state.counters["cycle_p99_us"] = cycle.p99 * 1e6;
  state.counters["sense_to_cmd_median_ms"] = lat.median * 1e3;
  state.counters["overruns"] = static_cast<double>(overruns);
}
BENCHMARK(BM_RealtimeLoop)->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

}  // namespace
