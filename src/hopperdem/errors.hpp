#pragma once
// Error types the command line turns into a message and a non-zero exit.
#include <stdexcept>
#include <string>

namespace hopperdem {

// Bad user input: a scenario or particle file, a key, a value. The message names the file,
// the key path or line, the value and what is allowed.
class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// A checkpoint that cannot be resumed: not one, truncated, corrupted, another format version.
class CheckpointError : public InputError {
public:
  using InputError::InputError;
};

// A run that cannot go on: NaN, absurd speeds, a particle outside the walls.
class SimulationError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// An output that could not be written (the path is in the message).
class OutputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

}  // namespace hopperdem
