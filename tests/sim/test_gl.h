#pragma once
// One OpenGL context for all the rendering tests of a program.

#include <memory>

#include "sim/gl_context.h"

namespace traytwin::sim::test_gl {

inline GlContext& Shared() {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  return *gl;
}

}  // namespace traytwin::sim::test_gl
