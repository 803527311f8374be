#pragma once
// The live view: a local web page that shows runs as they learn. The learner's thread only
// writes into preallocated lock-free buffers; an HTTP thread samples them at its own rate and
// streams the newest frame to each browser over Server-Sent Events, so a slow or closed
// client misses frames and the learner never waits for one.

#include <cstdint>
#include <memory>
#include <string>

#include "vrl/envs/env.h"
#include "vrl/experiment/learn.h"

namespace vrl::viewer {

/// What the page draws to scale: the failure region and the pole.
struct Scene {
  double x_max_m = 0.15;        ///< the hand fails beyond +-x_max_m
  double theta_max_deg = 12.0;  ///< the pole fails beyond +-theta_max_deg
  double pole_length_m = 0.9;
};

/// The scene of a run's config.
Scene scene_of(const experiment::Config& c);

/// Where and how a view is served.
struct ViewOptions {
  std::string host = "127.0.0.1";  ///< address to bind; 127.0.0.1 keeps the page on this machine
  int port = 0;                    ///< 0 picks a free port
  double frame_hz = 50.0;          ///< frames sampled per second (the control rate by default)
  int max_clients = 128;           ///< event streams served at once; more are refused with 503
  std::string title = "vrl";       ///< shown in the page's header
  Scene scene;
};

/// A running live view. Constructing it binds the address and starts the server threads;
/// destroying it sends the last frame and stops them. Throws core::InputError when the
/// address cannot be bound or the page's files cannot be found.
class LiveView {
 public:
  explicit LiveView(ViewOptions options);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  /// The page's address, http://HOST:PORT/.
  std::string url() const;
  int port() const;

  /// The observers of the named panel ("sim", "virtual", "real", ...), created on the first
  /// call with room for `max_trials` trials of history (0: 100000). Panels appear side by
  /// side in the page, in the order created. Call these before the run starts: creating a
  /// panel allocates; the observers themselves never lock or allocate. A panel's observers
  /// must be fed from one thread at a time. A new run in the same panel (trial numbers
  /// starting again) clears its history.
  experiment::RunObserver& observer_for(const std::string& panel, int max_trials = 0);
  envs::ControlObserver& control_observer_for(const std::string& panel, int max_trials = 0);

  /// Marks the panel's run as ended; the page says so, with `note` ("stop rule met", ...)
  /// when given. Only the first call for a panel counts. Destruction marks every panel.
  void finish(const std::string& panel, const std::string& note = "");

  /// Event streams open now.
  int clients() const;
  /// Frames written to clients so far, over all clients.
  std::uint64_t frames_sent() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vrl::viewer
