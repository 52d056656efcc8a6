#include "common/model/subpixel_buffer.h"

#include <cstring>

#include "common/base/chunk_pool.h"

#include "common/base/error.h"

namespace tessera {

namespace {
constexpr size_t kBlockBytes = SubpixelBuffer::kBlock * SubpixelBuffer::kBlock * sizeof(Subpixel);
constexpr size_t kChunkBlocks = chunk_pool::kChunkBytes / kBlockBytes;
static_assert(kChunkBlocks * kBlockBytes == chunk_pool::kChunkBytes);
}  // namespace

SubpixelBuffer::SubpixelBuffer(int64_t x0, int64_t y0, int64_t width, int64_t height, size_t* allocated_bytes)
    : x0_(x0),
      y0_(y0),
      width_(width),
      height_(height),
      blocks_x_((width + kBlock - 1) >> kBlockShift),
      blocks_y_((height + kBlock - 1) >> kBlockShift),
      groups_x_((blocks_x_ + kGroup - 1) >> kGroupShift),
      groups_y_((blocks_y_ + kGroup - 1) >> kGroupShift),
      groups_(size_t(groups_x_ * groups_y_)),
      allocated_bytes_(allocated_bytes) {
  TESSERA_CHECK(width > 0 && height > 0);
}

SubpixelBuffer::~SubpixelBuffer() {
  clear();
}

SubpixelBuffer::SubpixelBuffer(SubpixelBuffer&& o) noexcept
    : x0_(o.x0_),
      y0_(o.y0_),
      width_(o.width_),
      height_(o.height_),
      blocks_x_(o.blocks_x_),
      blocks_y_(o.blocks_y_),
      groups_x_(o.groups_x_),
      groups_y_(o.groups_y_),
      groups_(std::move(o.groups_)),
      allocated_(o.allocated_),
      allocated_groups_(o.allocated_groups_),
      chunks_(std::move(o.chunks_)),
      allocated_bytes_(o.allocated_bytes_),
      last_key_(o.last_key_),
      last_block_(o.last_block_) {
  o.last_key_ = -1;
  o.last_block_ = nullptr;
  o.groups_ = std::vector<std::unique_ptr<Group>>(groups_.size());
  o.allocated_ = o.allocated_groups_ = 0;
  o.chunks_.clear();
}

void SubpixelBuffer::allocateGroup(std::unique_ptr<Group>& g) {
  g = std::make_unique<Group>();
  ++allocated_groups_;
  if (allocated_bytes_) *allocated_bytes_ += sizeof(Group);
}

Subpixel* SubpixelBuffer::allocate() {
  if (allocated_ == chunks_.size() * kChunkBlocks) {
    chunks_.reserve(chunks_.size() + 1);  // before acquiring: a throw here loses no chunk
    chunks_.push_back(chunk_pool::acquire());
    if (allocated_bytes_) *allocated_bytes_ += chunk_pool::kChunkBytes;
  }
  Subpixel* b = static_cast<Subpixel*>(chunks_.back()) + (allocated_ % kChunkBlocks) * kBlock * kBlock;
  // A new block is a copy of an empty one: one memcpy instead of a loop of stores.
  static const std::vector<Subpixel> empty(kBlock * kBlock, Subpixel{kEmpty, 0});
  std::memcpy(b, empty.data(), kBlockBytes);
  ++allocated_;
  return b;
}

void SubpixelBuffer::mergeFrom(const SubpixelBuffer& other) {
  TESSERA_CHECK(other.x0_ == x0_ && other.y0_ == y0_ && other.width_ == width_ && other.height_ == height_);
  for (size_t gi = 0; gi < other.groups_.size(); ++gi) {
    const Group* src_group = other.groups_[gi].get();
    if (!src_group) continue;
    if (!groups_[gi]) allocateGroup(groups_[gi]);
    Group& dst_group = *groups_[gi];
    for (int k = 0; k < kGroup * kGroup; ++k) {
      const Subpixel* src = src_group->blocks[k];
      if (!src) continue;
      if (!dst_group.blocks[k]) dst_group.blocks[k] = allocate();
      Subpixel* dst = dst_group.blocks[k];
      for (int j = 0; j < kBlock * kBlock; ++j)
        if (closer(src[j], dst[j])) dst[j] = src[j];
    }
  }
}

void SubpixelBuffer::clear() {
  last_key_ = -1;
  last_block_ = nullptr;
  if (allocated_groups_ == 0) return;
  for (auto& g : groups_) g.reset();
  for (void* c : chunks_) chunk_pool::release(c);
  if (allocated_bytes_)
    *allocated_bytes_ -= chunks_.size() * chunk_pool::kChunkBytes + allocated_groups_ * sizeof(Group);
  chunks_.clear();
  allocated_ = allocated_groups_ = 0;
}

uint64_t SubpixelBuffer::activeCount() const {
  uint64_t n = 0;
  forEachActive([&](int64_t, int64_t, const Subpixel&) { ++n; });
  return n;
}

size_t SubpixelBuffer::memoryBytes() const {
  return groups_.size() * sizeof(groups_[0]) + allocated_groups_ * sizeof(Group) +
         chunks_.size() * chunk_pool::kChunkBytes;
}

}  // namespace tessera
