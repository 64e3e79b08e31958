# octomap_msgs/Octomap, as upstream (github.com/OctoMap/octomap_msgs, msg/Octomap.msg)
# defines it: Debian has no octomap_msgs package. Field names, types and order
# make the MD5 sum, so they must not change.
Header header

# true: `data` is liboctomap's writeBinaryData output (free/occupied bits, a .bt
# body); false: writeData output (every node's value, an .ot body).
bool binary

# liboctomap's tree type name, e.g. OcTree or ColorOcTree.
string id

# Edge length of the finest voxels, in metres.
float64 resolution

# The tree body, without the text header of a .bt / .ot file.
int8[] data
