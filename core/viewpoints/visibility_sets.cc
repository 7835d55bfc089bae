#include "core/viewpoints/visibility_sets.h"

#include <cassert>

namespace covplan {
namespace {

size_t VarintSize(uint32_t v) {
  size_t n = 1;
  for (; v >= 0x80; v >>= 7) ++n;
  return n;
}

uint8_t* PutVarint(uint32_t v, uint8_t* out) {
  for (; v >= 0x80; v >>= 7) *out++ = static_cast<uint8_t>(v | 0x80);
  *out++ = static_cast<uint8_t>(v);
  return out;
}

}  // namespace

VisibilitySets::VisibilitySets(const std::vector<std::vector<uint32_t>>& lists)
    : sets_(lists.size()) {
  for (size_t c = 0; c < lists.size(); ++c) Assign(c, lists[c]);
}

void VisibilitySets::Assign(size_t c, const std::vector<uint32_t>& ids) {
  // Sized first, so the set is allocated once at its exact size.
  size_t size = 0;
  uint32_t previous = 0;
  for (uint32_t id : ids) {
    size += VarintSize(id - previous);
    previous = id;
  }
  Entry& e = sets_[c];
  e.bytes.assign(size, 0);
  uint8_t* out = e.bytes.data();
  previous = 0;
  for (uint32_t id : ids) {
    out = PutVarint(id - previous, out);
    previous = id;
  }
  e.count = static_cast<uint32_t>(ids.size());
  e.last = ids.empty() ? 0 : ids.back();
}

void VisibilitySets::Append(VisibilitySets&& more) {
  assert(&more != this && "Append needs another VisibilitySets");
  for (Entry& e : more.sets_) sets_.push_back(std::move(e));
  more.sets_.clear();
}

void VisibilitySets::Truncate(size_t n) {
  assert(n <= sets_.size());
  sets_.resize(n);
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

std::vector<char> VisibilitySets::Seen(size_t target_count) const {
  std::vector<char> seen(target_count, 0);
  for (const VisibilitySet s : *this) {
    for (uint32_t t : s) seen[t] = 1;
  }
  return seen;
}

std::vector<std::vector<uint32_t>> VisibilitySets::ToLists() const {
  std::vector<std::vector<uint32_t>> lists;
  lists.reserve(sets_.size());
  for (const VisibilitySet s : *this) lists.push_back(s.ToVector());
  return lists;
}

}  // namespace covplan
