#pragma once
// A chain of DH links is a SerialChain built from DH links (serial_chain.hpp); the
// names below are kept for the code that builds and reads DH tables.
#include "alcal/kinematics/serial_chain.hpp"

namespace alcal {

using DhLink = ChainLink;
using DhChain = SerialChain;

}  // namespace alcal
