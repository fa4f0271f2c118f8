// SIGINT / SIGTERM for long runs: the first asks the trainer to stop cleanly (finish the step,
// checkpoint, exit 0); a second one exits at once.
#pragma once

namespace bsac::engine {

// Installs the handlers (idempotent), and ignores SIGXFSZ (a file-size limit fails writes).
void InstallStopSignals();
// True once a stop was asked for (by a signal or RequestStop).
bool StopRequested();
// The signal that asked, 0 when none did.
int StopSignal();
void RequestStop();
// Clears the request (tests, and a second run in the same process).
void ResetStopRequest();

}  // namespace bsac::engine
