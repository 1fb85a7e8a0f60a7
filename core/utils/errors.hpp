/// @file Error types and parameter checks shared by the whole core.
///
/// Parameter errors are std::invalid_argument (Python: ValueError), those that
/// would make the time step unstable StabilityError; a run that breaks down
/// (NaN, Mach limit) raises SimulationError (Python: cellflow.SimulationError,
/// a RuntimeError).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace cellflow {

/// A simulation that cannot go on (unstable, NaN, ...). The state is kept as it
/// was at the failing step so that it can be inspected.
class SimulationError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// Parameters that would make an explicit time step unstable (a friction too
/// large for the time step and the node mass). A parameter error
/// (std::invalid_argument; Python: cellflow.StabilityError, a ValueError), with
/// its own type so that callers such as the friction calibration can tell it
/// from a mistyped parameter without reading the message.
class StabilityError : public std::invalid_argument {
public:
  using std::invalid_argument::invalid_argument;
};

/// Throws std::invalid_argument "<object>: '<param>' must be <allowed> (got <value>)"
/// unless @p ok holds.
template <typename T>
void require(bool ok, char const *object, char const *param, char const *allowed, T const &value) {
  if (!ok) {
    std::ostringstream msg;
    msg << object << ": '" << param << "' must be " << allowed << " (got " << value << ")";
    throw std::invalid_argument(msg.str());
  }
}

} // namespace cellflow
