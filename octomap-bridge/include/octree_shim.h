// C++ side of the octomap-bridge cxx bridge: one opaque handle that owns either an
// octomap::OcTree or an octomap::ColorOcTree, plus the free functions Rust calls.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include "rust/cxx.h"

namespace octobridge {

struct SensorModelValues;

// Owns one tree. A variant (rather than two handle types) lets every operation be
// written once as a generic lambda while still calling each tree type's own,
// non-virtual methods (ColorOcTree::updateInnerOccupancy also averages colours).
class Tree {
 public:
  explicit Tree(std::unique_ptr<octomap::OcTree> tree);
  explicit Tree(std::unique_ptr<octomap::ColorOcTree> tree);

  bool is_colored() const;
  octomap::AbstractOccupancyOcTree& occupancy();
  const octomap::AbstractOccupancyOcTree& occupancy() const;
  octomap::ColorOcTree& color_tree();

  template <class Visitor>
  decltype(auto) visit(Visitor&& visitor) {
    return std::visit([&](auto& tree) -> decltype(auto) { return visitor(*tree); }, tree_);
  }
  template <class Visitor>
  decltype(auto) visit(Visitor&& visitor) const {
    return std::visit([&](const auto& tree) -> decltype(auto) { return visitor(std::as_const(*tree)); },
                      tree_);
  }

 private:
  std::variant<std::unique_ptr<octomap::OcTree>, std::unique_ptr<octomap::ColorOcTree>> tree_;
};

// Every leaf of a tree as parallel columns, filled by one traversal so that Rust
// crosses the FFI boundary once per column instead of once per leaf.
class LeafTable {
 public:
  rust::Slice<const float> centers() const;    // x y z per leaf
  rust::Slice<const double> sizes() const;     // edge length in metres
  rust::Slice<const uint8_t> depths() const;   // 0 = root, 16 = finest
  rust::Slice<const float> log_odds() const;
  rust::Slice<const uint8_t> colors() const;   // r g b per leaf; empty for an OcTree

  std::vector<float> centers_;
  std::vector<double> sizes_;
  std::vector<uint8_t> depths_;
  std::vector<float> log_odds_;
  std::vector<uint8_t> colors_;
};

std::unique_ptr<Tree> new_tree(double resolution, bool colored);
bool is_colored(const Tree& tree);

double resolution(const Tree& tree);
size_t node_count(const Tree& tree);
size_t leaf_count(const Tree& tree);
size_t memory_usage(const Tree& tree);

bool set_node_log_odds(Tree& tree, double x, double y, double z, float log_odds);
bool set_node_color(Tree& tree, double x, double y, double z, uint8_t r, uint8_t g, uint8_t b);
void update_inner_occupancy(Tree& tree);
void prune(Tree& tree);
void expand(Tree& tree);
void to_max_likelihood(Tree& tree);

void insert_point_cloud(Tree& tree, rust::Slice<const float> xyz, double origin_x, double origin_y,
                        double origin_z, double max_range);
bool search_occupancy(const Tree& tree, double x, double y, double z, double& occupancy);
std::unique_ptr<LeafTable> collect_leaves(const Tree& tree);

SensorModelValues sensor_model(const Tree& tree);
void set_prob_hit(Tree& tree, double probability);
void set_prob_miss(Tree& tree, double probability);
void set_clamping_thres_min(Tree& tree, double probability);
void set_clamping_thres_max(Tree& tree, double probability);
void set_occupancy_thres(Tree& tree, double probability);

std::unique_ptr<std::string> serialize_binary(const Tree& tree);
std::unique_ptr<std::string> serialize_full(const Tree& tree);
// The bodies alone, without the text header: writeBinaryData / writeData.
std::unique_ptr<std::string> serialize_binary_body(const Tree& tree);
std::unique_ptr<std::string> serialize_full_body(const Tree& tree);
std::unique_ptr<Tree> deserialize_binary(rust::Slice<const uint8_t> body, double resolution,
                                         size_t expected_nodes);
std::unique_ptr<Tree> deserialize_full(rust::Slice<const uint8_t> body, double resolution,
                                       bool colored, size_t expected_nodes);

}  // namespace octobridge
