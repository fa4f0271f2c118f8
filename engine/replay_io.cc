#include "engine/replay_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "io/replay_dump.h"

namespace bsac::engine {

void SaveReplayDump(const std::string& path, const algo::ReplayBuffer& buffer) {
  io::ReplayDumpHeader h;
  h.obs_size = buffer.obs_size();
  h.action_size = buffer.action_size();
  h.num_envs = buffer.num_envs();
  h.capacity = buffer.capacity();
  h.final_capacity = buffer.final_capacity();
  h.added = buffer.added();
  h.final_added = buffer.final_added();
  io::ReplayDumpWriter writer(path, h);
  const algo::ReplayBuffer::ConstStorage s = buffer.storage();
  const int64_t block = io::ReplayDumpWriter::kChunkRows;
  std::vector<uint8_t> term(block), trunc(block);
  using C = io::ReplayColumn;
  for (int64_t first = 0; first < h.size(); first += block) {
    const int64_t rows = std::min(block, h.size() - first);
    writer.Write(C::kObs, first, rows, s.obs + first * h.obs_size);
    writer.Write(C::kAction, first, rows, s.action + first * h.action_size);
    writer.Write(C::kReward, first, rows, s.reward + first);
    for (int64_t r = 0; r < rows; ++r) {
      term[r] = (s.flags[first + r] & algo::ReplayBuffer::kTerminatedFlag) ? 1 : 0;
      trunc[r] = (s.flags[first + r] & algo::ReplayBuffer::kTruncatedFlag) ? 1 : 0;
    }
    writer.Write(C::kTerminated, first, rows, term.data());
    writer.Write(C::kTruncated, first, rows, trunc.data());
    writer.Write(C::kFinalIndex, first, rows, s.final_index + first);
  }
  for (int64_t first = 0; first < h.final_rows(); first += block) {
    const int64_t rows = std::min(block, h.final_rows() - first);
    writer.Write(C::kFinalObs, first, rows, s.final_obs + first * h.obs_size);
    writer.Write(C::kFinalOwner, first, rows, s.final_owner + first);
  }
  writer.Write(C::kHeadNextObs, 0, h.num_envs, s.head_next);
  writer.Commit();
}

algo::ReplayBuffer LoadReplayDump(const std::string& path, const algo::ReplayBuffer& like) {
  const io::ReplayDumpReader reader(path);
  const io::ReplayDumpHeader& h = reader.header();
  // A forged capacity would otherwise allocate whatever the file claims.
  if (h.capacity != like.capacity() || h.obs_size != like.obs_size() ||
      h.action_size != like.action_size() || h.num_envs != like.num_envs() ||
      h.final_capacity != like.final_capacity()) {
    throw std::runtime_error(fmt::format(
        "{}: replay dump of capacity {} (final {}), {} obs, {} actions, {} envs; the run's buffer "
        "has capacity {} (final {}), {} obs, {} actions, {} envs",
        path, h.capacity, h.final_capacity, h.obs_size, h.action_size, h.num_envs,
        like.capacity(), like.final_capacity(), like.obs_size(), like.action_size(),
        like.num_envs()));
  }
  if (h.capacity % h.num_envs != 0) {
    throw std::runtime_error(path + ": replay capacity " + std::to_string(h.capacity) +
                             " is not a multiple of " + std::to_string(h.num_envs) + " envs");
  }
  algo::ReplayBuffer buffer(h.capacity, h.obs_size, h.action_size, h.num_envs, h.final_capacity);
  const algo::ReplayBuffer::Storage s = buffer.mutable_storage();
  const int64_t block = io::ReplayDumpWriter::kChunkRows;
  std::vector<uint8_t> term(block), trunc(block);
  using C = io::ReplayColumn;
  for (int64_t first = 0; first < h.size(); first += block) {
    const int64_t rows = std::min(block, h.size() - first);
    reader.Read(C::kObs, first, rows, s.obs + first * h.obs_size);
    reader.Read(C::kAction, first, rows, s.action + first * h.action_size);
    reader.Read(C::kReward, first, rows, s.reward + first);
    reader.Read(C::kTerminated, first, rows, term.data());
    reader.Read(C::kTruncated, first, rows, trunc.data());
    for (int64_t r = 0; r < rows; ++r) {
      s.flags[first + r] = (term[r] ? algo::ReplayBuffer::kTerminatedFlag : 0) |
                           (trunc[r] ? algo::ReplayBuffer::kTruncatedFlag : 0);
    }
    reader.Read(C::kFinalIndex, first, rows, s.final_index + first);
  }
  for (int64_t first = 0; first < h.final_rows(); first += block) {
    const int64_t rows = std::min(block, h.final_rows() - first);
    reader.Read(C::kFinalObs, first, rows, s.final_obs + first * h.obs_size);
    reader.Read(C::kFinalOwner, first, rows, s.final_owner + first);
  }
  reader.Read(C::kHeadNextObs, 0, h.num_envs, s.head_next);
  try {
    buffer.Restore(h.added, h.final_added);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what() + " (damaged replay dump?)");
  }
  return buffer;
}

}  // namespace bsac::engine
