#pragma once
// Where vrl's own data lives (the bundled models, the live view's page, the example configs):
// found from where vrl's code is, so that an installed vrl moves with its prefix.

#include <string>

namespace vrl::core {

/// vrl's data folder, the one that holds models/ (share/vrl under an install prefix or a build
/// folder): $VRL_DATA_DIR when it is set and not empty; else the nearest ancestor of the file
/// holding this code (the vrl program, the Python module, a plugin) that holds share/vrl/models;
/// else the same from the running program (/proc/self/exe: a plugin's host). Throws
/// core::InputError naming the places it looked when none holds the models.
std::string data_dir();

/// A file or folder under data_dir(), e.g. data_path("models/arm.xml").
std::string data_path(const std::string& relative);

}  // namespace vrl::core
