#include "core/viewpoints/visibility_sets.h"

namespace covplan {
namespace {

void PutVarint(uint32_t v, std::vector<uint8_t>& out) {
  while (v >= 0x80) {
    out.push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<uint8_t>(v));
}

}  // namespace

VisibilitySets::VisibilitySets(const std::vector<std::vector<uint32_t>>& lists)
    : sets_(lists.size()) {
  for (size_t c = 0; c < lists.size(); ++c) Assign(c, lists[c]);
}

void VisibilitySets::Assign(size_t c, const std::vector<uint32_t>& ids) {
  Entry& e = sets_[c];
  std::vector<uint8_t> bytes;
  bytes.reserve(ids.size() + ids.size() / 8 + 8);
  uint32_t previous = 0;
  for (uint32_t id : ids) {
    PutVarint(id - previous, bytes);
    previous = id;
  }
  bytes.shrink_to_fit();
  e.bytes = std::move(bytes);
  e.count = static_cast<uint32_t>(ids.size());
  e.last = ids.empty() ? 0 : ids.back();
}

size_t VisibilitySets::pair_count() const {
  size_t n = 0;
  for (const Entry& e : sets_) n += e.count;
  return n;
}

size_t VisibilitySets::byte_count() const {
  size_t n = 0;
  for (const Entry& e : sets_) n += e.bytes.size();
  return n;
}

std::vector<std::vector<uint32_t>> VisibilitySets::ToLists() const {
  std::vector<std::vector<uint32_t>> lists;
  lists.reserve(sets_.size());
  for (const VisibilitySet s : *this) lists.push_back(s.ToVector());
  return lists;
}

}  // namespace covplan
