// Implementation of the functions declared in include/octree_shim.h. Rust has already
// validated everything it passes in (finite coordinates, probabilities in (0, 1), file
// bodies whose structure was walked and counted), so these stay thin.
#include "octomap-bridge/include/octree_shim.h"

#include <sstream>
#include <stdexcept>
#include <streambuf>
#include <type_traits>

#include "octomap-bridge/src/ffi.rs.h"

namespace octobridge {

namespace {

template <class T>
constexpr bool is_color_octree = std::is_same_v<std::decay_t<T>, octomap::ColorOcTree>;

template <class T>
rust::Slice<const T> as_slice(const std::vector<T>& values) {
  return rust::Slice<const T>(values.data(), values.size());
}

// Reads straight from the Rust byte slice, so a large file is not copied again.
// liboctomap's readData/readBinaryData only call read(), never seek.
class ByteSliceBuffer : public std::streambuf {
 public:
  explicit ByteSliceBuffer(rust::Slice<const uint8_t> bytes) {
    char* begin = const_cast<char*>(reinterpret_cast<const char*>(bytes.data()));
    setg(begin, begin, begin + bytes.size());
  }
};

template <class OcTreeType>
std::unique_ptr<Tree> read_body(rust::Slice<const uint8_t> body, double resolution,
                                size_t expected_nodes, bool binary) {
  auto octree = std::make_unique<OcTreeType>(resolution);
  if (expected_nodes > 0) {
    ByteSliceBuffer buffer(body);
    std::istream stream(&buffer);
    if (binary) {
      octree->readBinaryData(stream);
    } else {
      octree->readData(stream);
    }
    if (!stream) {
      throw std::runtime_error("the tree data ended before the last node");
    }
  }
  if (octree->size() != expected_nodes) {
    throw std::runtime_error("read " + std::to_string(octree->size()) +
                             " nodes but the header announces " + std::to_string(expected_nodes));
  }
  return std::make_unique<Tree>(std::move(octree));
}

}  // namespace

Tree::Tree(std::unique_ptr<octomap::OcTree> tree) : tree_(std::move(tree)) {}
Tree::Tree(std::unique_ptr<octomap::ColorOcTree> tree) : tree_(std::move(tree)) {}

bool Tree::is_colored() const {
  return std::holds_alternative<std::unique_ptr<octomap::ColorOcTree>>(tree_);
}

octomap::AbstractOccupancyOcTree& Tree::occupancy() {
  return visit([](auto& tree) -> octomap::AbstractOccupancyOcTree& { return tree; });
}

const octomap::AbstractOccupancyOcTree& Tree::occupancy() const {
  return visit([](const auto& tree) -> const octomap::AbstractOccupancyOcTree& { return tree; });
}

octomap::ColorOcTree& Tree::color_tree() {
  if (!is_colored()) {
    throw std::logic_error("colour requested from an OcTree without colours");
  }
  return *std::get<std::unique_ptr<octomap::ColorOcTree>>(tree_);
}

rust::Slice<const float> LeafTable::centers() const { return as_slice(centers_); }
rust::Slice<const double> LeafTable::sizes() const { return as_slice(sizes_); }
rust::Slice<const uint8_t> LeafTable::depths() const { return as_slice(depths_); }
rust::Slice<const float> LeafTable::log_odds() const { return as_slice(log_odds_); }
rust::Slice<const uint8_t> LeafTable::colors() const { return as_slice(colors_); }

std::unique_ptr<Tree> new_tree(double resolution, bool colored) {
  if (colored) {
    return std::make_unique<Tree>(std::make_unique<octomap::ColorOcTree>(resolution));
  }
  return std::make_unique<Tree>(std::make_unique<octomap::OcTree>(resolution));
}

bool is_colored(const Tree& tree) { return tree.is_colored(); }

double resolution(const Tree& tree) { return tree.occupancy().getResolution(); }
size_t node_count(const Tree& tree) { return tree.occupancy().size(); }
size_t memory_usage(const Tree& tree) { return tree.occupancy().memoryUsage(); }

size_t leaf_count(const Tree& tree) {
  return tree.visit([](const auto& octree) { return octree.getNumLeafNodes(); });
}

bool set_node_log_odds(Tree& tree, double x, double y, double z, float log_odds) {
  return tree.visit([&](auto& octree) {
    octomap::OcTreeKey key;
    if (!octree.coordToKeyChecked(x, y, z, key)) {
      return false;
    }
    // Lazy: a bulk load sets many leaves; Rust remembers to refresh the inner nodes once.
    return octree.setNodeValue(key, log_odds, /*lazy_eval=*/true) != nullptr;
  });
}

bool set_node_color(Tree& tree, double x, double y, double z, uint8_t r, uint8_t g, uint8_t b) {
  octomap::ColorOcTree& octree = tree.color_tree();
  octomap::OcTreeKey key;
  if (!octree.coordToKeyChecked(x, y, z, key)) {
    return false;
  }
  return octree.setNodeColor(key, r, g, b) != nullptr;
}

void update_inner_occupancy(Tree& tree) {
  tree.visit([](auto& octree) { octree.updateInnerOccupancy(); });
}

void prune(Tree& tree) { tree.occupancy().prune(); }
void expand(Tree& tree) { tree.occupancy().expand(); }
void to_max_likelihood(Tree& tree) { tree.occupancy().toMaxLikelihood(); }

void insert_point_cloud(Tree& tree, rust::Slice<const float> xyz, double origin_x, double origin_y,
                        double origin_z, double max_range) {
  octomap::Pointcloud cloud;
  cloud.reserve(xyz.size() / 3);
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
    cloud.push_back(xyz[i], xyz[i + 1], xyz[i + 2]);
  }
  const octomap::point3d origin(static_cast<float>(origin_x), static_cast<float>(origin_y),
                                static_cast<float>(origin_z));
  tree.visit([&](auto& octree) { octree.insertPointCloud(cloud, origin, max_range); });
}

bool search_occupancy(const Tree& tree, double x, double y, double z, double& occupancy) {
  return tree.visit([&](const auto& octree) {
    octomap::OcTreeKey key;
    if (!octree.coordToKeyChecked(x, y, z, key)) {
      return false;
    }
    const auto* node = octree.search(key);
    if (node == nullptr) {
      return false;
    }
    occupancy = node->getOccupancy();
    return true;
  });
}

std::unique_ptr<LeafTable> collect_leaves(const Tree& tree) {
  auto table = std::make_unique<LeafTable>();
  tree.visit([&](const auto& octree) {
    const size_t leaves = octree.getNumLeafNodes();
    table->centers_.reserve(3 * leaves);
    table->sizes_.reserve(leaves);
    table->depths_.reserve(leaves);
    table->log_odds_.reserve(leaves);
    if constexpr (is_color_octree<decltype(octree)>) {
      table->colors_.reserve(3 * leaves);
    }
    for (auto it = octree.begin_leafs(), end = octree.end_leafs(); it != end; ++it) {
      const octomap::point3d center = it.getCoordinate();
      table->centers_.insert(table->centers_.end(), {center.x(), center.y(), center.z()});
      table->sizes_.push_back(it.getSize());
      table->depths_.push_back(static_cast<uint8_t>(it.getDepth()));
      table->log_odds_.push_back(it->getLogOdds());
      if constexpr (is_color_octree<decltype(octree)>) {
        const auto color = it->getColor();
        table->colors_.insert(table->colors_.end(), {color.r, color.g, color.b});
      }
    }
  });
  return table;
}

SensorModelValues sensor_model(const Tree& tree) {
  const auto& octree = tree.occupancy();
  SensorModelValues values;
  values.prob_hit = octree.getProbHit();
  values.prob_miss = octree.getProbMiss();
  values.clamping_thres_min = octree.getClampingThresMin();
  values.clamping_thres_max = octree.getClampingThresMax();
  values.occupancy_thres = octree.getOccupancyThres();
  return values;
}

void set_prob_hit(Tree& tree, double probability) { tree.occupancy().setProbHit(probability); }
void set_prob_miss(Tree& tree, double probability) { tree.occupancy().setProbMiss(probability); }
void set_clamping_thres_min(Tree& tree, double probability) {
  tree.occupancy().setClampingThresMin(probability);
}
void set_clamping_thres_max(Tree& tree, double probability) {
  tree.occupancy().setClampingThresMax(probability);
}
void set_occupancy_thres(Tree& tree, double probability) {
  tree.occupancy().setOccupancyThres(probability);
}

std::unique_ptr<std::string> serialize_binary(const Tree& tree) {
  std::ostringstream stream;
  // writeBinaryConst, not writeBinary: the latter first turns the caller's tree into its
  // maximum-likelihood version and prunes it, a surprising side effect for a "save".
  if (!tree.occupancy().writeBinaryConst(stream)) {
    throw std::runtime_error("writeBinaryConst failed");
  }
  return std::make_unique<std::string>(stream.str());
}

std::unique_ptr<std::string> serialize_full(const Tree& tree) {
  std::ostringstream stream;
  if (!tree.occupancy().write(stream)) {
    throw std::runtime_error("AbstractOcTree::write failed");
  }
  return std::make_unique<std::string>(stream.str());
}

std::unique_ptr<std::string> serialize_binary_body(const Tree& tree) {
  std::ostringstream stream;
  if (!tree.occupancy().writeBinaryData(stream)) {
    throw std::runtime_error("writeBinaryData failed");
  }
  return std::make_unique<std::string>(stream.str());
}

std::unique_ptr<std::string> serialize_full_body(const Tree& tree) {
  std::ostringstream stream;
  if (!tree.occupancy().writeData(stream)) {
    throw std::runtime_error("writeData failed");
  }
  return std::make_unique<std::string>(stream.str());
}

std::unique_ptr<Tree> deserialize_binary(rust::Slice<const uint8_t> body, double resolution,
                                         size_t expected_nodes) {
  return read_body<octomap::OcTree>(body, resolution, expected_nodes, /*binary=*/true);
}

std::unique_ptr<Tree> deserialize_full(rust::Slice<const uint8_t> body, double resolution,
                                       bool colored, size_t expected_nodes) {
  if (colored) {
    return read_body<octomap::ColorOcTree>(body, resolution, expected_nodes, /*binary=*/false);
  }
  return read_body<octomap::OcTree>(body, resolution, expected_nodes, /*binary=*/false);
}

}  // namespace octobridge
