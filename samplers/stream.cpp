// Philox4x32-10 streams with the counter layout of reference/campaign.md §B1.2.
#include <cassert>

#include <Random123/philox.h>

#include "samplers/samplers.hpp"

namespace breakup::samplers {

std::uint32_t parameter_slot(std::string_view name) {
  // 64-bit FNV-1a (offset basis and prime of Fowler, Noll and Vo).
  std::uint64_t hash = 0xcbf29ce484222325ull;
  for (const char character : name) {
    hash ^= static_cast<unsigned char>(character);
    hash *= 0x100000001b3ull;
  }
  constexpr std::uint64_t kSlotRange = std::uint64_t{kFirstPostProcessingSlot} - kFirstParameterSlot;
  return static_cast<std::uint32_t>(kFirstParameterSlot + hash % kSlotRange);
}

Stream::Stream(std::uint64_t seed, std::uint64_t run_id, std::uint32_t slot)
    : key_{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)},
      slot_(slot),
      run_low_(static_cast<std::uint32_t>(run_id)),
      run_high_(static_cast<std::uint32_t>(run_id >> 32)) {}

std::uint64_t Stream::bits(std::uint64_t draw) const {
  assert(draw < kDrawCount);
  const r123::Philox4x32::ctr_type counter{
      {static_cast<std::uint32_t>(draw >> 1), slot_, run_low_, run_high_}};
  const r123::Philox4x32::key_type key{{key_[0], key_[1]}};
  const r123::Philox4x32::ctr_type block = r123::Philox4x32{}(counter, key);
  const std::size_t first_word = 2 * static_cast<std::size_t>(draw & 1);
  return (std::uint64_t{block[first_word]} << 32) | block[first_word + 1];
}

double Stream::uniform01(std::uint64_t draw) const {
  constexpr double kTwoToMinus52 = 0x1p-52;
  return (static_cast<double>(bits(draw) >> 12) + 0.5) * kTwoToMinus52;
}

}  // namespace breakup::samplers
