#pragma once
// SIGINT/SIGTERM handling for long runs: the handler only raises a flag; the run loop polls
// stop_requested() between steps, writes a checkpoint and returns cleanly.
namespace agglo::tools {

void install_interrupt_handlers();  // idempotent
bool stop_requested();
void clear_stop_request();  // for tests

}  // namespace agglo::tools
