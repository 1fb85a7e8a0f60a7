/// @file Declarations of the per-domain binding functions.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>

namespace cellflow {
class System;
}

namespace cellflow::bindings {
void bind_shapes(pybind11::module_ &m);
void bind_lb(pybind11::module_ &m);
void bind_system(pybind11::module_ &m);
void bind_io(pybind11::module_ &m);
void bind_particles(pybind11::module_ &m, pybind11::class_<System, std::shared_ptr<System>> &c);
void bind_oif(pybind11::module_ &m, pybind11::class_<System, std::shared_ptr<System>> &c);
} // namespace cellflow::bindings
