#include "core/model/distance_field.h"

#include <algorithm>
#include <cmath>

#include "core/util/byte_io.h"

namespace covplan {
namespace {
constexpr uint32_t kMagic = 0x46445343;  // "CSDF"
constexpr uint32_t kVersion = 1;
constexpr int kBlockVoxels = DistanceField::kBlock * DistanceField::kBlock * DistanceField::kBlock;
}  // namespace

DistanceField::DistanceField(const Eigen::Vector3d& origin, double voxel_m,
                             const Eigen::Vector3i& dims, double truncation_m)
    : origin_(origin),
      voxel_m_(voxel_m),
      truncation_m_(truncation_m),
      quantum_(truncation_m / 32767.0),
      dims_(dims) {}

const int16_t* DistanceField::Block(uint64_t key) const {
  auto it = block_index_.find(key);
  return it == block_index_.end() ? nullptr : &values_[size_t{it->second} * kBlockVoxels];
}

bool DistanceField::Get(int i, int j, int k, float* distance) const {
  if (!InGrid(i, j, k)) return false;
  const int16_t* block = Block(BlockKey(i / kBlock, j / kBlock, k / kBlock));
  if (block == nullptr) return false;
  const int16_t q = block[((k % kBlock) * kBlock + j % kBlock) * kBlock + i % kBlock];
  if (q == kUnknown) return false;
  *distance = Dequantise(q);
  return true;
}

int16_t* DistanceField::MutableBlock(int bi, int bj, int bk) {
  const uint64_t key = BlockKey(bi, bj, bk);
  auto [it, inserted] = block_index_.emplace(key, static_cast<uint32_t>(block_keys_.size()));
  if (inserted) {
    block_keys_.push_back(key);
    values_.resize(values_.size() + kBlockVoxels, kUnknown);
  }
  return &values_[size_t{it->second} * kBlockVoxels];
}

int16_t DistanceField::Quantise(double distance) const {
  const double clamped = std::clamp<double>(distance, -truncation_m_, truncation_m_);
  return static_cast<int16_t>(std::lround(clamped / quantum_));
}

void DistanceField::Set(int i, int j, int k, float distance) {
  if (!InGrid(i, j, k)) return;
  int16_t* block = MutableBlock(i / kBlock, j / kBlock, k / kBlock);
  block[((k % kBlock) * kBlock + j % kBlock) * kBlock + i % kBlock] = Quantise(distance);
}

void DistanceField::AdoptBlocks(DistanceField&& other) {
  for (size_t b = 0; b < other.block_keys_.size(); ++b) {
    block_index_.emplace(other.block_keys_[b], static_cast<uint32_t>(block_keys_.size()));
    block_keys_.push_back(other.block_keys_[b]);
    values_.insert(values_.end(), other.values_.begin() + b * kBlockVoxels,
                   other.values_.begin() + (b + 1) * kBlockVoxels);
  }
  other = DistanceField();
}

void DistanceField::ReserveBlocks(size_t blocks) {
  block_keys_.reserve(blocks);
  values_.reserve(blocks * kBlockVoxels);
  block_index_.reserve(blocks);
}

void DistanceField::ShrinkToFit() {
  block_keys_.shrink_to_fit();
  values_.shrink_to_fit();
}

void DistanceField::SortBlocks() {
  std::vector<uint32_t> order(block_keys_.size());  // order[n]: the block that goes to slot n
  for (uint32_t b = 0; b < order.size(); ++b) order[b] = b;
  std::sort(order.begin(), order.end(),
            [&](uint32_t a, uint32_t b) { return block_keys_[a] < block_keys_[b]; });
  // The permutation applied cycle by cycle: each block is moved once, through one scratch block.
  std::vector<int16_t> scratch(kBlockVoxels);
  auto slot = [&](size_t n) { return values_.begin() + n * kBlockVoxels; };
  for (size_t start = 0; start < order.size(); ++start) {
    if (order[start] == start) continue;
    std::copy_n(slot(start), kBlockVoxels, scratch.begin());
    const uint64_t start_key = block_keys_[start];
    size_t n = start;
    while (order[n] != start) {
      const size_t from = order[n];
      std::copy_n(slot(from), kBlockVoxels, slot(n));
      block_keys_[n] = block_keys_[from];
      order[n] = static_cast<uint32_t>(n);
      n = from;
    }
    std::copy_n(scratch.begin(), kBlockVoxels, slot(n));
    block_keys_[n] = start_key;
    order[n] = static_cast<uint32_t>(n);
  }
  for (size_t n = 0; n < block_keys_.size(); ++n)
    block_index_[block_keys_[n]] = static_cast<uint32_t>(n);
}

size_t DistanceField::band_voxel_count() const {
  return static_cast<size_t>(
      std::count_if(values_.begin(), values_.end(), [](int16_t q) { return q != kUnknown; }));
}

bool DistanceField::Distance(const Eigen::Vector3f& p, float* distance) const {
  Eigen::Vector3f unused;
  return DistanceAndGradient(p, distance, &unused);
}

bool DistanceField::DistanceAndGradient(const Eigen::Vector3f& p, float* distance,
                                        Eigen::Vector3f* gradient) const {
  // Continuous voxel coordinates of p relative to voxel centres.
  const Eigen::Vector3d u =
      (p.cast<double>() - origin_) / voxel_m_ - Eigen::Vector3d::Constant(0.5);
  const int i = static_cast<int>(std::floor(u.x())), j = static_cast<int>(std::floor(u.y())),
            k = static_cast<int>(std::floor(u.z()));
  const double fx = u.x() - i, fy = u.y() - j, fz = u.z() - k;
  float c[2][2][2];
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        if (!Get(i + dx, j + dy, k + dz, &c[dz][dy][dx])) return false;
      }
    }
  }
  // Trilinear interpolation and its partial derivatives.
  const double c00 = c[0][0][0] * (1 - fx) + c[0][0][1] * fx;
  const double c10 = c[0][1][0] * (1 - fx) + c[0][1][1] * fx;
  const double c01 = c[1][0][0] * (1 - fx) + c[1][0][1] * fx;
  const double c11 = c[1][1][0] * (1 - fx) + c[1][1][1] * fx;
  const double c0 = c00 * (1 - fy) + c10 * fy;
  const double c1 = c01 * (1 - fy) + c11 * fy;
  *distance = static_cast<float>(c0 * (1 - fz) + c1 * fz);
  const double dx0 = (c[0][0][1] - c[0][0][0]) * (1 - fy) + (c[0][1][1] - c[0][1][0]) * fy;
  const double dx1 = (c[1][0][1] - c[1][0][0]) * (1 - fy) + (c[1][1][1] - c[1][1][0]) * fy;
  const double gx = dx0 * (1 - fz) + dx1 * fz;
  const double gy = ((c10 - c00) * (1 - fz) + (c11 - c01) * fz);
  const double gz = c1 - c0;
  *gradient = (Eigen::Vector3d(gx, gy, gz) / voxel_m_).cast<float>();
  return true;
}

std::string DistanceField::Serialize() const {
  ByteWriter w;
  w.Put(kMagic);
  w.Put(kVersion);
  w.Put(origin_);
  w.Put(voxel_m_);
  w.Put(truncation_m_);
  w.Put(dims_);
  w.PutVector(block_keys_);
  w.PutVector(values_);
  return std::move(w.bytes());
}

absl::StatusOr<DistanceField> DistanceField::Deserialize(const std::string& bytes) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0;
  DistanceField f;
  if (!r.Get(magic) || magic != kMagic || !r.Get(version) || version != kVersion) {
    return absl::DataLossError("not a covplan distance field (bad magic or version)");
  }
  if (!r.Get(f.origin_) || !r.Get(f.voxel_m_) || !r.Get(f.truncation_m_) || !r.Get(f.dims_) ||
      !r.GetVector(f.block_keys_) || !r.GetVector(f.values_) || !r.AtEnd() ||
      f.values_.size() != f.block_keys_.size() * kBlockVoxels || !(f.voxel_m_ > 0) ||
      !(f.truncation_m_ > 0)) {
    return absl::DataLossError("distance field file is truncated or inconsistent");
  }
  f.quantum_ = f.truncation_m_ / 32767.0;
  for (uint32_t b = 0; b < f.block_keys_.size(); ++b) f.block_index_.emplace(f.block_keys_[b], b);
  return f;
}

bool DistanceField::operator==(const DistanceField& o) const {
  return origin_ == o.origin_ && voxel_m_ == o.voxel_m_ && truncation_m_ == o.truncation_m_ &&
         dims_ == o.dims_ && block_keys_ == o.block_keys_ && values_ == o.values_;
}

}  // namespace covplan
