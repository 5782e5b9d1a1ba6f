// The host brick cache of a volume streamed from its file (docs/model.md section 15.1): the
// bricks' voxels as read, keyed by their index in one brick grid of one streamed volume, at
// most `capacity` bytes of them, the least recently used evicted first. Free of OpenCL.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>

#include "volcast/scene.h"
#include "volcast/volume.h"

namespace volcast::ocl {

class BrickCache {
 public:
  // The cache for bricks of `grid` (a label: "4x4x2") of `volume` within `capacity` bytes;
  // another volume, grid or capacity forgets every brick held
  void use(const std::shared_ptr<const StreamedVolume>& volume, const std::string& grid, std::uint64_t capacity) {
    if (volume == volume_ && grid == grid_ && capacity == capacity_) return;
    clear();
    volume_ = volume, grid_ = grid, capacity_ = capacity;
  }
  void clear() {
    held_.clear();
    order_.clear();
    bytes_ = 0;
  }
  // Brick `index`, now the most recently used; null where it is not held
  std::shared_ptr<const Volume> find(int index) {
    const auto it = held_.find(index);
    if (it == held_.end()) return nullptr;
    order_.splice(order_.begin(), order_, it->second.second);
    return it->second.first;
  }
  // Holds brick `index` (not held yet), evicting the least recently used until it fits; a
  // brick larger than the capacity is not held
  void insert(int index, std::shared_ptr<const Volume> brick) {
    const std::uint64_t size = brick->size_bytes();
    if (size > capacity_) return;
    while (bytes_ + size > capacity_ && !order_.empty()) {
      const int last = order_.back();
      bytes_ -= held_.at(last).first->size_bytes();
      held_.erase(last);
      order_.pop_back();
    }
    order_.push_front(index);
    held_.emplace(index, std::make_pair(std::move(brick), order_.begin()));
    bytes_ += size;
  }
  std::uint64_t bytes() const { return bytes_; }  // the voxel bytes held now
  std::uint64_t capacity() const { return capacity_; }

 private:
  std::shared_ptr<const StreamedVolume> volume_;
  std::string grid_;
  std::uint64_t capacity_ = 0, bytes_ = 0;
  std::list<int> order_;  // most recently used first
  std::unordered_map<int, std::pair<std::shared_ptr<const Volume>, std::list<int>::iterator>> held_;
};

}  // namespace volcast::ocl
