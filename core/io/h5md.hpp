/// @file H5MD trajectory output (https://www.nongnu.org/h5md/, version 1.1),
/// written directly from the particle arrays through the HDF5 C library.
///
/// Layout: /h5md (version, creator), /particles/all/box (periodic edges),
/// /particles/all/{position,velocity,force}/{step,time,value} with value of
/// shape (frames, n, 3), /particles/all/species (n) the particle types and
/// /particles/all/cell (n) the cell ids (-1: no cell), both as they were when
/// the file was created (time-independent). Every frame is flushed
/// to disk, so a crash keeps the frames written before it. HDF5 stays out of
/// this header (it is only included by h5md.cpp).
#pragma once

#include <memory>
#include <string>

namespace cellflow {
class System;
}

namespace cellflow::io {

class H5mdWriter {
public:
  /// Creates @p path (append = false; an existing file is an error unless
  /// overwrite) or appends to an H5MD file written by CellFlow for the same
  /// box and number of particles, dropping frames at or after the system's
  /// current step (a run restarted from a checkpoint writes them again).
  /// @throws std::invalid_argument naming the file and the problem.
  H5mdWriter(std::string const &path, System const &system, bool append, bool overwrite);
  ~H5mdWriter();
  H5mdWriter(H5mdWriter const &) = delete;
  H5mdWriter &operator=(H5mdWriter const &) = delete;

  /// Appends one frame: positions, velocities, forces at the system's step and time.
  /// @throws std::runtime_error if the file cannot be written (disk full, ...).
  void write(System const &system);
  long long frames() const;
  void close();
  std::string const &path() const { return m_path; }

private:
  void create(System const &system);
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  std::string m_path;
};

} // namespace cellflow::io
