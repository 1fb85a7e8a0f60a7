/// @file Declarations of the per-domain binding functions.
#pragma once

#include <pybind11/pybind11.h>

namespace cellflow::bindings {
void bind_shapes(pybind11::module_ &m);
void bind_lb(pybind11::module_ &m);
void bind_system(pybind11::module_ &m);
} // namespace cellflow::bindings
