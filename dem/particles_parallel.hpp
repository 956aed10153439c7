#pragma once
// The DEM's loops run on flow's ThreadPool (flow/thread_pool.hpp), the one thread pool of agglo.
#include "flow/thread_pool.hpp"

namespace agglo::dem {
using flow::ThreadPool;
}  // namespace agglo::dem
