// VisibilitySets: per candidate, the ascending ids of the targets it sees (the reward stage's
// result, paper §III-C), stored compactly: the gaps between successive ids as LEB128 varints
// (the first id as its gap from 0). Neighbouring targets have neighbouring ids (the sampler
// emits them triangle by triangle), so a gap mostly takes one byte, against four in a uint32
// list: Willow Garage's 60.9 M pairs take 1.01 bytes each.
//
// A set is read as a forward range of uint32_t ids (`for (uint32_t t : sets[c])`), in ascending
// order; size() and back() are O(1). Sets are written whole by Assign; Assign on distinct
// candidates may run concurrently (the reward stage fills candidates in parallel); reads are
// thread-safe among themselves, not concurrently with an Assign of the same candidate.
#ifndef COVPLAN_CORE_VIEWPOINTS_VISIBILITY_SETS_H_
#define COVPLAN_CORE_VIEWPOINTS_VISIBILITY_SETS_H_

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <vector>

namespace covplan {

class VisibilitySet {
 public:
  class iterator {
   public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = uint32_t;
    using difference_type = std::ptrdiff_t;
    using pointer = const uint32_t*;
    using reference = uint32_t;

    iterator() = default;
    uint32_t operator*() const { return value_; }
    iterator& operator++() {
      assert(left_ > 0 && "increment past the end of a VisibilitySet");
      if (--left_ > 0) value_ += Next();
      return *this;
    }
    iterator operator++(int) {
      iterator before = *this;
      ++*this;
      return before;
    }
    // Iterators of one set compare by position (the ids left).
    bool operator==(const iterator& o) const { return left_ == o.left_; }

   private:
    friend class VisibilitySet;
    iterator(const uint8_t* bytes, uint32_t left) : bytes_(bytes), left_(left) {
      if (left_ > 0) value_ = Next();
    }
    uint32_t Next() {
      uint32_t v = 0;
      for (int shift = 0;; shift += 7) {
        const uint8_t b = *bytes_++;
        v |= static_cast<uint32_t>(b & 0x7F) << shift;
        if ((b & 0x80) == 0) return v;
      }
    }
    const uint8_t* bytes_ = nullptr;
    uint32_t left_ = 0;
    uint32_t value_ = 0;
  };
  using const_iterator = iterator;

  VisibilitySet(const uint8_t* bytes, uint32_t count, uint32_t last)
      : bytes_(bytes), count_(count), last_(last) {}
  iterator begin() const { return iterator(bytes_, count_); }
  iterator end() const { return iterator(); }
  size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  uint32_t back() const { return last_; }  // the largest id; the set must not be empty
  std::vector<uint32_t> ToVector() const { return std::vector<uint32_t>(begin(), end()); }

 private:
  const uint8_t* bytes_;
  uint32_t count_;
  uint32_t last_;
};

class VisibilitySets {
 public:
  VisibilitySets() = default;
  explicit VisibilitySets(size_t candidates) : sets_(candidates) {}
  // The same sets, encoded (tests, benchmarks and small instances spell sets as lists); each
  // list must be ascending without repeats.
  VisibilitySets(const std::vector<std::vector<uint32_t>>& lists);  // NOLINT: same value

  // Replaces candidate c's set by `ids`, which must be ascending without repeats.
  void Assign(size_t c, const std::vector<uint32_t>& ids);
  // Moves `more`'s sets behind these: candidate i of `more` becomes candidate n + i, n the size
  // before the call. `more` must be another object; it is left empty.
  void Append(VisibilitySets&& more);
  // Keeps the first n candidates' sets (n <= size()).
  void Truncate(size_t n);

  size_t size() const { return sets_.size(); }  // candidates
  bool empty() const { return sets_.empty(); }
  VisibilitySet operator[](size_t c) const {
    const Entry& e = sets_[c];
    return VisibilitySet(e.bytes.data(), e.count, e.last);
  }
  // All candidate-target pairs, and the bytes their encoding takes.
  size_t pair_count() const;
  size_t byte_count() const;
  std::vector<std::vector<uint32_t>> ToLists() const;
  // Per target, 1 when some candidate sees it (every id must be < target_count): one pass over
  // all pairs, so callers compute it once and hand it on.
  std::vector<char> Seen(size_t target_count) const;

  // Candidates in order, each as its VisibilitySet (`for (const auto& v : sets)`).
  class iterator {
   public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = VisibilitySet;
    using difference_type = std::ptrdiff_t;
    using pointer = void;
    using reference = VisibilitySet;
    iterator() = default;
    VisibilitySet operator*() const { return (*sets_)[c_]; }
    iterator& operator++() {
      ++c_;
      return *this;
    }
    iterator operator++(int) {
      iterator before = *this;
      ++c_;
      return before;
    }
    bool operator==(const iterator& o) const { return c_ == o.c_; }

   private:
    friend class VisibilitySets;
    iterator(const VisibilitySets* sets, size_t c) : sets_(sets), c_(c) {}
    const VisibilitySets* sets_ = nullptr;
    size_t c_ = 0;
  };
  iterator begin() const { return iterator(this, 0); }
  iterator end() const { return iterator(this, sets_.size()); }

 private:
  struct Entry {
    std::vector<uint8_t> bytes;
    uint32_t count = 0;
    uint32_t last = 0;
  };
  std::vector<Entry> sets_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_VISIBILITY_SETS_H_
