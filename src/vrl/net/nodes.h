#pragma once
// Every networked node, for the programs that run them: the robot (robot_node.h), the device
// and the tracker (device_node.h, tracker_node.h, on the shared sensor_node.h), virtual space
// (virtual_node.h), and what they share (node.h: NodeLogic and the serve loop; event_log.h;
// setpoint_guard.h). The simulated nodes wrap the same pieces as the embedded environments.

#include "vrl/net/device_node.h"
#include "vrl/net/event_log.h"
#include "vrl/net/node.h"
#include "vrl/net/robot_node.h"
#include "vrl/net/setpoint_guard.h"
#include "vrl/net/tracker_node.h"
#include "vrl/net/virtual_node.h"
