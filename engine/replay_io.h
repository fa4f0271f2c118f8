// Replay dumps of a learner's buffer (io/replay_dump.h's format): the ring written in row
// blocks, so that a million-row Humanoid buffer needs no second copy in memory; atomic like
// checkpoints.
#pragma once

#include <string>

#include "algo/replay.h"

namespace bsac::engine {

void SaveReplayDump(const std::string& path, const algo::ReplayBuffer& buffer);
// A buffer equal to the dumped one (sampling gives the same batches). Throws on a damaged or
// inconsistent file, and, before anything is allocated, on a dump whose geometry (capacity,
// observation and action sizes, envs, final-observation capacity) is not `like`'s: the buffer
// the run would restore into.
algo::ReplayBuffer LoadReplayDump(const std::string& path, const algo::ReplayBuffer& like);

}  // namespace bsac::engine
